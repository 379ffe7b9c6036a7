"""The C exports compiled for a target: a linked image whose symbols give the A2L's addresses.

``TARGETS`` names the targets and the compiler and flags of each:

- ``host``: the host's C compiler (``$CC``, else ``cc``, else ``gcc``), a
  shared object ``<prefix>_host.so`` (``-O2 -shared -fPIC``), e.g. for
  software in the loop;
- ``cortex-m4``: ``arm-none-eabi-gcc -mcpu=cortex-m4 -mthumb
  -mfloat-abi=hard -mfpu=fpv4-sp-d16`` (single-precision FPU), an image
  ``<prefix>_cortex-m4.elf``;
- ``cortex-m0``: ``arm-none-eabi-gcc -mcpu=cortex-m0 -mthumb
  -mfloat-abi=soft`` (no FPU), an image ``<prefix>_cortex-m0.elf``.

The Cortex images are linked without start files or C library
(``-nostdlib -nostartfiles``, libgcc only), with a lookup as entry point and
every generated array kept, so their addresses are those of the tables in
the order the sources define them; the firmware's own link places them
elsewhere, but the sizes, types and the absence of soft-float or 64-bit
division routines are those the firmware gets.
"""

from __future__ import annotations

import os
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path

from surrogate._compiler import find_compiler
from surrogate.errors import InputError

__all__ = ["TARGETS", "Target", "target_compiler", "build_target", "image_name"]

_STD = ("-std=c99", "-O2", "-Wall", "-Wextra", "-Wdouble-promotion")
_BARE = ("-nostdlib", "-nostartfiles")


@dataclass(frozen=True)
class Target:
    """How to compile the C exports for one target."""

    compilers: tuple[str, ...]  # the first one found on the PATH is used
    flags: tuple[str, ...]
    suffix: str  # of the image's file name
    install: str  # how to get the compiler, for the error without one


_ARM_INSTALL = ("install the GNU Arm toolchain (Debian/Ubuntu: apt install gcc-arm-none-eabi "
                "libnewlib-arm-none-eabi)")

#: Target name -> how the C exports are compiled for it.
TARGETS = {
    "host": Target(("cc", "gcc"), (*_STD, "-shared", "-fPIC"), ".so",
                   "install a C compiler (Debian/Ubuntu: apt install gcc) or set $CC"),
    "cortex-m4": Target(("arm-none-eabi-gcc",), (*_STD, "-mcpu=cortex-m4", "-mthumb",
                                                "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16", *_BARE),
                        ".elf", _ARM_INSTALL),
    "cortex-m0": Target(("arm-none-eabi-gcc",), (*_STD, "-mcpu=cortex-m0", "-mthumb",
                                                "-mfloat-abi=soft", *_BARE), ".elf",
                        _ARM_INSTALL),
}


def image_name(target: str, prefix: str) -> str:
    """File name of the image built for ``target``: ``<prefix>_<target>.elf`` (host ``.so``)."""
    return f"{prefix}_{target}{TARGETS[target].suffix}"


def target_compiler(target: str) -> str:
    """Path of the compiler of ``target``; without one, an InputError naming the fix."""
    if target not in TARGETS:
        raise InputError(f"export target must be one of {', '.join(TARGETS)}, got {target!r}")
    t = TARGETS[target]
    names = ((os.environ.get("CC"),) if target == "host" else ()) + t.compilers
    cc = find_compiler(names)
    if cc is not None:
        return cc
    raise InputError(f"export target {target!r} needs {' or '.join(t.compilers)}, which is not "
                     f"on the PATH; {t.install}, or leave the target out ([export] target, "
                     "--target)")


def build_target(target: str, sources: dict[str, str], prefix: str = "crossing") -> bytes:
    """The image of the C ``sources`` (file name -> text) compiled and linked for ``target``.

    ``sources`` holds the files of the ``c`` and/or ``cint`` exports (their
    headers too); the ``.c`` files are compiled together. The entry point of
    a Cortex image is ``<prefix>_cav`` (``<prefix>_cav_int`` without the
    float export).

    Raises
    ------
    InputError
        No compiler for the target, no C source, or a failed build (with the
        compiler's first message).
    """
    cc = target_compiler(target)
    c_files = sorted(n for n in sources if n.endswith(".c"))
    if not c_files:
        raise InputError(f"export target {target!r} compiles the C exports, but none is among "
                         "the formats; add c or cint to the formats, or leave the target out")
    entry = f"{prefix}_cav" if f"{prefix}_table.c" in c_files else f"{prefix}_cav_int"
    link = () if target == "host" else (f"-Wl,-e,{entry}",)
    with tempfile.TemporaryDirectory(prefix="surrogate-target-") as d:
        for name, text in sources.items():
            Path(d, name).write_text(text)
        out = Path(d, image_name(target, prefix))
        cmd = [cc, *TARGETS[target].flags, *link, "-I", d, *(str(Path(d, n)) for n in c_files),
               *(() if target == "host" else ("-lgcc",)), "-o", str(out)]
        r = subprocess.run(cmd, capture_output=True, text=True)
        if r.returncode != 0:
            first = next((ln for ln in r.stderr.splitlines() if ln.strip()), "no message")
            raise InputError(f"building the C export for {target!r} with {Path(cc).name} failed "
                             f"({first.strip()}); check the compiler installation")
        return out.read_bytes()
