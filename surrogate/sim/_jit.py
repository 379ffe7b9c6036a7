"""The decorator of the simulator's compiled functions: numba ``njit`` with an
on-disk cache that follows the source.

numba's own cache checks only the timestamp of the file of the function it
loads, not of the compiled functions it calls, and freezes module constants
into the machine code: after an edit of ``forces.py`` alone, ``step_forces``
(in ``stepforces.py``) would still run the old contact law from its cache.
:func:`compiled` therefore caches into a directory named by a hash of every
module of :mod:`surrogate.sim` and the numba version, so any change to the
simulator's source compiles everything afresh. The directory is the package's
``__pycache__`` if it is writable, else ``$XDG_CACHE_HOME/surrogate`` (or
``~/.cache/surrogate``); with neither, functions compile once per process.

LLVM optimises the simulator's functions at level 1 (:func:`opt_level`, around
each trial; numba's default is 3), unless ``NUMBA_OPT`` is set: without fast-math
the levels compute the same IEEE operations, so the trajectories are bitwise
those of level 3 (the reference runs of ``tests/sim/test_sim_bitwise.py``), the
step is as fast (14.5 against 15.0 µs per
step of the paper trial) and the first run on a machine compiles in 13–14 s
instead of 17 s (level 2: 14 s; level 0 runs the step at 28 µs).
"""

from __future__ import annotations

import contextlib
import hashlib
import os
from pathlib import Path

import numba

__all__ = ["compiled", "opt_level"]

_SOURCE = Path(__file__).resolve().parent


def _source_tag() -> str:
    h = hashlib.sha256(numba.__version__.encode())
    for path in sorted(_SOURCE.glob("*.py")):
        h.update(path.name.encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


def _cache_dir() -> str | None:
    user = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "surrogate"
    for base in (_SOURCE / "__pycache__", user):
        path = base / f"numba-{_source_tag()}"
        try:
            path.mkdir(parents=True, exist_ok=True)
            probe = path / f".probe-{os.getpid()}"
            probe.write_bytes(b"")
            probe.unlink()
        except OSError:
            continue
        return str(path)
    return None


_CACHE_DIR = _cache_dir()


@contextlib.contextmanager
def opt_level():
    """Compile what is compiled inside at LLVM level 1 (see the module), unless
    ``NUMBA_OPT`` is set; numba's level is restored on leaving, so that other code's
    functions compile at their own (only the machine-code level of numba's code
    generator is fixed by the first compilation of a process, ours or another's)."""
    if "NUMBA_OPT" in os.environ:
        yield
        return
    before = numba.config.OPT
    numba.config.OPT = type(before)(1)
    try:
        yield
    finally:
        numba.config.OPT = before


def compiled(fn):
    """``numba.njit`` ``fn``, cached on disk under the source's hash (see the module)."""
    if _CACHE_DIR is None:
        return numba.njit(fn)
    before = numba.config.CACHE_DIR
    numba.config.CACHE_DIR = _CACHE_DIR  # read when caching is enabled, at decoration
    try:
        return numba.njit(cache=True)(fn)
    finally:
        numba.config.CACHE_DIR = before
