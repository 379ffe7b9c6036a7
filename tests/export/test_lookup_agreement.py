"""Every lookup of a table gives the same policy, c_AV and τ: Python, float C, integer C, MATLAB.

The table is the paper-shaped one with a checkerboard ``torque_policy`` (every
cell's neighbours hold the other code, so a tie sent the wrong way shows).
Each implementation in :data:`IMPLEMENTATIONS` is evaluated at every
breakpoint and every midpoint between breakpoints, on both axes and in all
combinations, and at NaN, +inf and -inf in either coordinate (and both):

- the policy equals the unified rule everywhere: the nearest breakpoint cell
  on each axis, a point on a midpoint going to the upper cell, the table's
  policy fallback for a non-finite input;
- c_AV and τ: a ``FLOAT32`` implementation equals the compiled float C bit
  for bit; every other one is within its documented bound of the float64
  reference :func:`~surrogate.export.lookup` (1e-5 relative for single
  precision, the stated ``IntLayout`` bound for the integer-only C).

The integer-only C takes Q-format integers (inputs through
:func:`~surrogate.export.to_q`): it has no non-finite input, so it is
evaluated on the finite points only. MATLAB's lookup runs in GNU Octave,
which CI installs (the test fails there without it, and skips elsewhere).

An implementation is one :class:`Implementation` line: a name, the kind of
its c_AV and τ arithmetic, and a function ``(table, workdir) -> evaluate``
with ``evaluate(vc_m_s, ho_m) -> (cav_ns_mm, tau_nm, policy)``.
"""

from __future__ import annotations

import ctypes
import subprocess
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from conftest import require_tool
from scipy.io import loadmat, savemat

from surrogate.export import (
    cint_sources,
    export_table,
    fallbacks,
    int_layout,
    lookup,
    lookup_policy,
    policy_codes,
    policy_midpoints,
    to_q,
)
from surrogate.export.interp import policy_fallback
from surrogate.optimise.table import CrossingTable

FLOAT64, FLOAT32, INTEGER = "float64", "float32", "integer"
NONFINITE = (np.nan, np.inf, -np.inf)


@dataclass(frozen=True)
class Implementation:
    """One lookup of a table under test."""

    name: str
    kind: str  # FLOAT64, FLOAT32 (bit for bit with the float C) or INTEGER
    make: Callable  # (table, workdir) -> evaluate(vc_m_s, ho_m) -> (cav, tau, policy)
    finite_only: bool = False


def _python(table, workdir):
    """The float64 reference for c_AV and τ, the float32 reference for the policy."""
    cav_fb, tau_fb = fallbacks(table)
    codes, fb = policy_codes(table), policy_fallback(table)

    def evaluate(vc, ho):
        return (lookup(table.grid("cav_ns_mm"), table.vc_m_s, table.ho_m, vc, ho, cav_fb),
                lookup(table.grid("tau_nm"), table.vc_m_s, table.ho_m, vc, ho, tau_fb),
                lookup_policy(codes, table.vc_m_s, table.ho_m, vc, ho, fb))
    return evaluate


def _control(table, workdir):
    """The vehicle controller's lookup, :class:`surrogate.control.TableLookup` (float32)."""
    from surrogate.control import TableLookup

    look = TableLookup(table)

    def evaluate(vc, ho):
        pts = list(zip(np.asarray(vc, float).tolist(), np.asarray(ho, float).tolist(),
                       strict=True))
        return (np.array([look.cav_ns_mm(v, h) for v, h in pts], dtype=np.float32),
                np.array([look.tau_nm(v, h) for v, h in pts], dtype=np.float32),
                np.array([look.policy(v, h) for v, h in pts], dtype=int))
    return evaluate


def _compile(workdir: Path, source: Path) -> ctypes.CDLL:
    gcc = require_tool("gcc")
    lib = workdir / f"lib{source.stem}.so"
    r = subprocess.run([gcc, "-std=c99", "-O2", "-ffp-contract=off", "-fPIC", "-shared",
                        "-o", str(lib), str(source)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return ctypes.CDLL(str(lib))


def _float_c(table, workdir):
    """``crossing_cav``, ``crossing_tau``, ``crossing_policy`` of the compiled float C."""
    export_table(table, workdir, ["c"])
    lib = _compile(workdir, workdir / "crossing_table.c")
    fns = [getattr(lib, f"crossing_{n}") for n in ("cav", "tau", "policy")]
    for fn, ret in zip(fns, (ctypes.c_float, ctypes.c_float, ctypes.c_int), strict=True):
        fn.restype, fn.argtypes = ret, [ctypes.c_float, ctypes.c_float]

    def evaluate(vc, ho):
        pts = list(zip(np.asarray(vc, np.float32).tolist(), np.asarray(ho, np.float32).tolist(),
                       strict=True))
        return tuple(np.array([fn(v, h) for v, h in pts], dtype=dt)
                     for fn, dt in zip(fns, (np.float32, np.float32, int), strict=True))
    return evaluate


def _int_c(table, workdir):
    """The compiled integer-only C at ``to_q`` of the inputs, scaled back to N s/mm and N m."""
    h, c = cint_sources(table)
    (workdir / "crossing_table_int.h").write_text(h)
    (workdir / "crossing_table_int.c").write_text(c)
    lib = _compile(workdir, workdir / "crossing_table_int.c")
    fns = [getattr(lib, f"crossing_{n}_int") for n in ("cav", "tau", "policy")]
    for fn, ret in zip(fns, (ctypes.c_int16, ctypes.c_int16, ctypes.c_int), strict=True):
        fn.restype, fn.argtypes = ret, [ctypes.c_int32, ctypes.c_int32]
    L = int_layout(table)

    def evaluate(vc, ho):
        pts = list(zip(to_q(vc, L.vc_frac_bits).tolist(), to_q(ho, L.ho_frac_bits).tolist(),
                       strict=True))
        cav, tau, pol = (np.array([fn(v, h) for v, h in pts]) for fn in fns)
        return (L.cav.offset + L.cav.scale * cav, L.tau.offset + L.tau.scale * tau, pol)
    return evaluate


def _matlab(table, workdir):
    """``[cav, tau, policy] = crossing_lookup(S, vc, ho)`` in GNU Octave."""
    octave = require_tool("octave-cli")
    export_table(table, workdir, ["mat"])

    def evaluate(vc, ho):
        savemat(workdir / "pts.mat", {"vc": np.asarray(vc, float)[:, None],
                                      "ho": np.asarray(ho, float)[:, None]})
        script = ("S = load('crossing_table.mat'); P = load('pts.mat'); "
                  "[cav, tau, policy] = crossing_lookup(S, P.vc, P.ho); "
                  "save('-v6', 'out.mat', 'cav', 'tau', 'policy');")
        r = subprocess.run([octave, "--norc", "--quiet", "--eval", script], cwd=workdir,
                           capture_output=True, text=True, timeout=300)
        assert r.returncode == 0, r.stderr + r.stdout
        o = loadmat(workdir / "out.mat")
        return tuple(np.ravel(o[k]) for k in ("cav", "tau", "policy"))
    return evaluate


IMPLEMENTATIONS = [
    Implementation("python", FLOAT64, _python),
    Implementation("float-c", FLOAT32, _float_c),
    Implementation("control", FLOAT32, _control),
    Implementation("integer-c", INTEGER, _int_c, finite_only=True),
    Implementation("matlab", FLOAT64, _matlab),
]


@pytest.fixture(scope="module")
def table(paper_table):
    """The paper table with a checkerboard of torque policies."""
    t = paper_table
    i, j = np.meshgrid(np.arange(t.vc_m_s.size), np.arange(t.ho_m.size), indexing="ij")
    frame = t.frame.copy()
    frame["torque_policy"] = np.where((i + j).ravel() % 2 == 1, "hold-speed", "constant")
    return CrossingTable(frame, t.vc_m_s, t.ho_m, dict(t.meta))


def _axis(bp):
    """Breakpoints and midpoints interleaved, with the policy cell each falls in."""
    pts = np.empty(2 * bp.size - 1)
    pts[0::2], pts[1::2] = bp, policy_midpoints(bp)
    return pts, (np.arange(pts.size) + 1) // 2  # a midpoint belongs to the upper cell


@pytest.fixture(scope="module")
def points(table):
    """(vc, ho, expected policy) at every combination, then the non-finite points."""
    vc, cv = _axis(table.vc_m_s)
    ho, ch = _axis(table.ho_m)
    V, H = (a.ravel() for a in np.meshgrid(vc, ho, indexing="ij"))
    CV, CH = (a.ravel() for a in np.meshgrid(cv, ch, indexing="ij"))
    expected = policy_codes(table)[CV, CH]
    bad_vc, bad_ho = [], []
    for x in NONFINITE:
        bad_vc += [np.full(ho.size, x), vc, np.full(len(NONFINITE), x)]
        bad_ho += [ho, np.full(vc.size, x), np.array(NONFINITE)]
    bad = (np.concatenate(bad_vc), np.concatenate(bad_ho))
    n_bad = bad[0].size
    return (np.concatenate([V, bad[0]]), np.concatenate([H, bad[1]]),
            np.concatenate([expected, np.full(n_bad, policy_fallback(table))]), V.size)


@pytest.fixture(scope="module")
def results(table, points, tmp_path_factory):
    """Name -> (cav, tau, policy) of each implementation, computed on first use."""
    vc, ho, _, n_finite = points
    cache = {}

    def get(impl: Implementation):
        if impl.name not in cache:
            evaluate = impl.make(table, tmp_path_factory.mktemp(impl.name))
            k = n_finite if impl.finite_only else vc.size
            cache[impl.name] = tuple(np.asarray(a) for a in evaluate(vc[:k], ho[:k]))
        return cache[impl.name]
    return get


def test_the_points_cover_ties_and_both_codes(table, points):
    vc, ho, expected, n_finite = points
    nv, nh = 2 * table.vc_m_s.size - 1, 2 * table.ho_m.size - 1
    assert n_finite == nv * nh and set(np.unique(expected[:n_finite])) == {0, 1}
    assert np.sum(~np.isfinite(vc)) == 3 * nh + 9 and np.sum(~np.isfinite(ho)) == 3 * nv + 9


@pytest.mark.parametrize("impl", IMPLEMENTATIONS, ids=[i.name for i in IMPLEMENTATIONS])
def test_policy_follows_the_unified_rule(impl, points, results):
    _, _, expected, n_finite = points
    policy = results(impl)[2]
    want = expected[:n_finite] if impl.finite_only else expected
    wrong = np.flatnonzero(policy.astype(int) != want)
    assert wrong.size == 0, f"{impl.name}: {wrong.size} points differ, first at {wrong[:5]}"


@pytest.mark.parametrize("impl", IMPLEMENTATIONS, ids=[i.name for i in IMPLEMENTATIONS])
def test_cav_and_tau_agree(impl, table, points, results):
    reference = results(IMPLEMENTATIONS[0])
    float_c = results(next(i for i in IMPLEMENTATIONS if i.name == "float-c"))
    got = results(impl)
    k = points[3] if impl.finite_only else points[0].size
    layout = int_layout(table)
    for n, (col, bound) in enumerate((("cav_ns_mm", layout.cav_bound_ns_mm),
                                      ("tau_nm", layout.tau_bound_nm))):
        ref, val = reference[n][:k].astype(float), got[n].astype(float)
        scale = max(1.0, float(np.abs(table.grid(col)).max()))
        if impl.kind == FLOAT32:
            assert np.array_equal(got[n], float_c[n][:k]), (impl.name, col)
            err = np.abs(val - ref) / np.maximum(np.abs(ref), 1e-6 * scale)
            assert err.max() <= 1e-5, (impl.name, col, err.max())
        elif impl.kind == INTEGER:
            assert np.abs(val - ref).max() <= bound, (impl.name, col)
        else:
            assert np.abs(val - ref).max() <= 1e-12 * scale, (impl.name, col)
