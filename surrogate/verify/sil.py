"""Software in the loop: the exported C lookup, compiled and called through ctypes.

:func:`build_library` writes the table's C export
(:func:`surrogate.export.c_sources`) and compiles ``crossing_table.c`` with
the system C compiler (``$CC``, else ``cc``, else ``gcc``) into a shared
library, kept in the user's private build cache
(:mod:`surrogate.verify.sil_cache`: keyed by the source, the compiler and the
flags; every library checked against its record before it is used; a failed
build never kept). :func:`load_lookup` loads it. :class:`CLookup` calls its
``<prefix>_cav``, ``<prefix>_tau`` and, when the export has it,
``<prefix>_policy`` (1: constant torque, 0: hold-speed), as ``int
<prefix>_policy(float vc_m_s, float ho_m)``; the argument types and order are
read from the prototypes in ``<prefix>_table.h``, so that every function is
called with ``vc_m_s`` and ``ho_m`` where its prototype names them.

When the table carries a flight law, :func:`load_flight_law` gives a
:class:`CFlightLaw`: ``<prefix>_flight_reset`` and ``<prefix>_flight_step``
of the same library, with the interface of its Python twin
:class:`~surrogate.control.flight.FlightLaw` (``step`` and ``reset``),
called at the cheapest path ctypes offers: argument types set once, the
state and the output float allocated once and passed by reference.
"""

from __future__ import annotations

import ctypes
import json
import os
import re
import shutil
import subprocess
from pathlib import Path

from surrogate.control.lookup import Decision
from surrogate.errors import InputError
from surrogate.verify.sil_cache import (
    build_key,
    check_private_dir,
    compiler_identity,
    entry_is_sound,
    find_compiler,
    make_record,
    new_build_dir,
    open_cache,
    record_path,
)

__all__ = ["CompilerMissing", "SilBuildError", "BUILD_FAILURE", "find_compiler",
           "build_library", "load_lookup", "CLookup", "CFLAGS", "CFlightLaw", "load_flight_law"]

CFLAGS = ("-std=c99", "-O2", "-ffp-contract=off", "-fPIC", "-shared")
"""Flags of the build: single-precision steps exactly as written (no fused multiply-add)."""

_CTYPES = {"float": ctypes.c_float, "double": ctypes.c_double, "int": ctypes.c_int}


class CompilerMissing(RuntimeError):
    """No C compiler on this machine."""


class SilBuildError(InputError):
    """The C lookup could not be built or loaded.

    A verification trial that fails with it is stored with a message starting
    with :data:`BUILD_FAILURE`, and is run again by the next verification.
    """


BUILD_FAILURE = "SilBuildError:"
"""How the message of a trial whose C lookup could not be built or loaded starts."""


def build_library(table, prefix: str = "crossing", cache_dir=None) -> tuple[Path, Path]:
    """Compile the table's C export, or find it in the cache; return (shared library, header).

    Parameters
    ----------
    table : CrossingTable
    prefix : str
        Prefix of the exported names.
    cache_dir : path, optional
        The build cache (default: :func:`~surrogate.verify.sil_cache.cache_dir`); it
        must be the user's and writable by no one else.

    Raises
    ------
    CompilerMissing
        Without a C compiler.
    InputError
        A cache directory that is not private to the user.
    SilBuildError
        When the compiler fails (its name, exit code and first error line).
    """
    from surrogate.export import c_sources

    h, c = c_sources(table, prefix)
    cc = find_compiler()
    if cc is None:
        raise CompilerMissing("no C compiler (cc or gcc) found")
    flags = tuple(CFLAGS)
    key = build_key(h, c, compiler_identity(cc), flags)
    root = open_cache(cache_dir)
    where = root / key[:32]
    lib = where / f"lib{prefix}_table.so"
    header = where / f"{prefix}_table.h"
    if where.exists():
        check_private_dir(where)
        if entry_is_sound(lib, header, key, h, c):
            return lib, header
    _build(cc, flags, key, h, c, root, where, lib, header)
    return lib, header


def _build(cc, flags, key, h, c, root, where, lib, header) -> None:
    """Compile in a private directory under ``root``; move the header, the library and,
    last, its record into ``where``. Nothing is left in the cache by a failure."""
    tmp = new_build_dir(root)
    try:
        src = tmp / Path(header.name).with_suffix(".c").name
        (tmp / header.name).write_text(h)
        src.write_text(c)
        try:
            proc = subprocess.run([cc, *flags, "-o", lib.name, src.name, "-lm"], cwd=tmp,
                                  capture_output=True, text=True, errors="replace")
        except OSError as exc:
            raise SilBuildError(f"C compiler {cc} cannot be run ({exc}); set CC to a working "
                                "C compiler") from None
        built = tmp / lib.name
        if proc.returncode != 0 or not built.is_file():
            raise SilBuildError(_failure(cc, proc, src.name))
        os.chmod(built, 0o700)
        os.chmod(tmp / header.name, 0o600)
        record = tmp / record_path(lib).name
        record.write_text(json.dumps(make_record(key, h, c, built.read_bytes(),
                                                 compiler_identity(cc), flags), indent=1))
        os.chmod(record, 0o600)
        where.mkdir(mode=0o700, exist_ok=True)
        check_private_dir(where)
        record_path(lib).unlink(missing_ok=True)  # an entry being replaced is never sound
        os.replace(tmp / header.name, header)
        os.replace(built, lib)
        os.replace(record, record_path(lib))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def _failure(cc: str, proc, source: str) -> str:
    """One line: the compiler, its exit code and its first error line."""
    lines = [ln.strip() for ln in (proc.stderr + "\n" + proc.stdout).splitlines() if ln.strip()]
    first = next((ln for ln in lines if "error" in ln.lower()), lines[0] if lines else "")
    if proc.returncode == 0:
        return (f"C compiler {cc} exited with code 0 but wrote no library from {source}; set "
                "CC to a working C compiler")
    if not first:
        return (f"C compiler {cc} failed with exit code {proc.returncode} and no message "
                f"building {source}; set CC to a working C compiler (cc or gcc)")
    return (f"C compiler {cc} failed with exit code {proc.returncode} building {source}: "
            f"{first}; check the export, or set CC to a working C compiler")


def load_lookup(table, prefix: str = "crossing", cache_dir=None) -> CLookup:
    """The compiled C lookup of ``table`` (:func:`build_library`), loaded.

    A library that does not load is removed from the cache and raises
    :class:`SilBuildError`.
    """
    lib, header = build_library(table, prefix, cache_dir)
    try:
        return CLookup(lib, header, prefix)
    except OSError as exc:
        for p in (record_path(lib), lib):
            p.unlink(missing_ok=True)
        raise SilBuildError(f"the library {str(lib)!r} built from the C export cannot be "
                            f"loaded ({exc}); it was removed from the cache; check the C "
                            "compiler (CC)") from None


def _prototype(header_text: str, name: str):
    """(return type, [(type, argument name), ...]) of function ``name``, or None."""
    m = re.search(rf"\b(float|double|int)\s+{re.escape(name)}\s*\(([^)]*)\)\s*;", header_text)
    if m is None:
        return None
    args = []
    for part in m.group(2).split(","):
        words = part.replace("const", " ").split()
        if len(words) != 2 or words[0] not in _CTYPES:
            raise InputError(f"{name}: cannot call the prototype ({m.group(0)}) through "
                             "ctypes; export the table again")
        args.append((words[0], words[1]))
    return m.group(1), args


class CLookup:
    """Decisions from the compiled C lookup of a table.

    Parameters
    ----------
    library, header : path
        The shared library and header :func:`build_library` returns.
    """

    def __init__(self, library, header, prefix: str = "crossing"):
        self.library = Path(library)
        self._lib = ctypes.CDLL(str(self.library))
        text = Path(header).read_text()
        self._cav = self._bind(text, f"{prefix}_cav", required=True)
        self._tau = self._bind(text, f"{prefix}_tau", required=True)
        self._policy = self._bind(text, f"{prefix}_policy", required=False)

    def _bind(self, header_text, name, required):
        proto = _prototype(header_text, name)
        if proto is None:
            if required:
                raise InputError(f"the C export has no function {name}; export the table again")
            return None
        ret, args = proto
        fn = getattr(self._lib, name)
        fn.restype = _CTYPES[ret]
        fn.argtypes = [_CTYPES[t] for t, _ in args]
        names = [a for _, a in args]
        if sorted(names) != ["ho_m", "vc_m_s"]:
            raise InputError(f"{name} takes ({', '.join(names)}), expected vc_m_s and ho_m")
        return fn, names

    @staticmethod
    def _call(bound, vc_m_s, ho_m):
        fn, names = bound
        vals = {"vc_m_s": float(vc_m_s), "ho_m": float(ho_m)}
        return fn(*(vals[n] for n in names))

    @property
    def has_policy(self) -> bool:
        """Whether the export has a policy function."""
        return self._policy is not None

    def policy(self, vc_m_s: float, ho_m: float) -> int:
        """The policy code at ``(vc_m_s, ho_m)`` (1 constant τ; 1 without a policy function)."""
        if self._policy is None:
            return 1
        return int(self._call(self._policy, vc_m_s, ho_m))

    def decide(self, vc_m_s: float, ho_m: float) -> Decision:
        """c_AV and the torque policy at ``(vc_m_s, ho_m)``: τ, or None to hold speed."""
        cav = float(self._call(self._cav, vc_m_s, ho_m))
        if self.policy(vc_m_s, ho_m) == 0:
            return Decision(cav, None)
        return Decision(cav, float(self._call(self._tau, vc_m_s, ho_m)))


class _FlightState(ctypes.Structure):
    """``<prefix>_flight_state`` (its size is checked against the library's)."""

    _fields_ = [("ground_speed_rad_s", ctypes.c_float), ("candidate_rad_s", ctypes.c_float),
                ("low_periods", ctypes.c_uint32), ("air_periods", ctypes.c_uint32),
                ("airborne", ctypes.c_uint8), ("armed", ctypes.c_uint8)]


class CFlightLaw:
    """The compiled C flight law of a table, with the interface of its Python twin.

    Parameters
    ----------
    library : path
        The shared library ``build_library`` returns for a table with a flight law.
    prefix : str
        Prefix of the exported names.
    params : FlightLawParams, optional
        The parameters the library was exported with (``params.control_period_s`` is the
        rate the simulator calls it at).
    """

    def __init__(self, library, prefix: str = "crossing", params=None):
        self.library = Path(library)
        self.params = params
        lib = ctypes.CDLL(str(self.library))
        try:
            size = ctypes.c_uint32.in_dll(lib, f"{prefix}_flight_state_bytes").value
            step = getattr(lib, f"{prefix}_flight_step")
            reset = getattr(lib, f"{prefix}_flight_reset")
        except (ValueError, AttributeError):
            raise InputError(f"the C export has no flight law ({prefix}_flight_step); give the "
                             "table a flight law (meta['flight']) and export it again") from None
        if size != ctypes.sizeof(_FlightState):
            raise InputError(f"{prefix}_flight_state holds {size} bytes, expected "
                             f"{ctypes.sizeof(_FlightState)}; export the table again")
        f, vp = ctypes.c_float, ctypes.c_void_p
        # the pointers go as plain addresses (c_void_p): the cheapest argument ctypes converts
        step.argtypes = [vp, f, f, f, f, f, f, vp]
        step.restype = ctypes.c_int
        reset.argtypes = [vp]
        reset.restype = None
        self._lib, self._step, self._reset_fn = lib, step, reset
        self.state = _FlightState()
        self._out = ctypes.c_float()
        self._state_ref = ctypes.addressof(self.state)
        self._out_ref = ctypes.addressof(self._out)
        self.reset()

    def reset(self) -> None:
        """Back to the ground phase (``<prefix>_flight_reset``)."""
        self._reset_fn(self._state_ref)

    @property
    def airborne(self) -> bool:
        """Whether the law is in its flight phase."""
        return bool(self.state.airborne)

    def step(self, pitch_rad: float, pitch_rate_rad_s: float, accel_x_m_s2: float,
             accel_z_m_s2: float, wheel_front_rad_s: float,
             wheel_rear_rad_s: float) -> tuple[bool, float]:
        """One control period (``<prefix>_flight_step``): (commands the wheels, torque N m)."""
        on = self._step(self._state_ref, pitch_rad, pitch_rate_rad_s, accel_x_m_s2,
                        accel_z_m_s2, wheel_front_rad_s, wheel_rear_rad_s, self._out_ref)
        return on != 0, self._out.value


def load_flight_law(table, prefix: str = "crossing", cache_dir=None) -> CFlightLaw:
    """The compiled C flight law of ``table`` (``build_library``), loaded and reset.

    Raises
    ------
    InputError
        A table without a flight law (``meta["flight"]``).
    """
    if table.meta.get("flight") is None:
        raise InputError("the table has no flight law (meta['flight']); give it one "
                         "(surrogate.control.flight_meta.flight_meta) before loading its C")
    lib, _ = build_library(table, prefix, cache_dir)
    try:
        from surrogate.control.flight import FlightLawParams

        return CFlightLaw(lib, prefix, FlightLawParams.from_dict(table.meta["flight"]["params"]))
    except OSError as exc:
        for p in (record_path(lib), lib):
            p.unlink(missing_ok=True)
        raise SilBuildError(f"the library {str(lib)!r} built from the C export cannot be "
                            f"loaded ({exc}); it was removed from the cache; check the C "
                            "compiler (CC)") from None
