"""Integer-only C export: Q-format inputs, int16 maps, integer interpolation.

``<prefix>_table_int.c`` holds no float or double operation, so it builds
for an FPU-less part (Cortex-M0, ``-mfloat-abi=soft``) without the
soft-float routines. Its semantics, which :func:`lookup_int` reproduces
bit for bit:

1. the inputs are ``int32`` in Q-format: ``vc_q = round(vc_m_s * 2**F_vc)``
   and ``ho_q = round(ho_m * 2**F_ho)`` (:func:`to_q`), with the frac bits
   ``F`` of :class:`IntLayout` (as many as keep every breakpoint below
   ``2**30``, at most 30); the breakpoints are stored the same way. A table
   is refused when a breakpoint does not fit (``2**30`` or more even in Q0)
   or two neighbours lie less than two Q steps apart (the rounded midpoints
   would not fall strictly between them, nor the error bound be finite);
2. each input is clamped to its breakpoint range and located as in
   :func:`~surrogate.export.interp.lookup` (index ``i``); the fraction is
   ``u = floor(2**15 (x - bp[i]) / (bp[i+1] - bp[i]))`` in Q15;
3. with the codes biased to ``c = q + 32768`` (unsigned), ``a = c00 (2**15
   - v) + c01 v``, ``b = c10 (2**15 - v) + c11 v`` (exact, below ``2**31``),
   ``r = a (2**15 - u) + b u`` (Q30, below ``2**46``), and the result is the
   int16 code ``floor((r + 2**29) / 2**30) - 32768``. The C computes both
   the fraction and the rounding exactly in 32-bit integers (the fraction by
   a 16-step binary long division, the blend split into 15-bit halves), so
   it calls no 64-bit division or multiplication routine
   (``__aeabi_uldivmod``, ``__aeabi_ldivmod``, ``__aeabi_lmul``) on a
   Cortex-M0, and takes the same steps for every input;
4. the physical value is ``OFFSET + SCALE * code`` (the constants of
   :func:`~surrogate.export.interp.quantise`).

The torque policy, ``<prefix>_policy_int(vc_q, ho_q)``, is the code of the
breakpoint cell nearest to the point on each axis: the midpoints
``mid[k] = (bp[k] + bp[k+1]) / 2``, computed in double, are stored in the
inputs' Q-format (:func:`to_q`), and the index is the number of them ``<=``
the input, so a point on a midpoint goes up (:func:`lookup_policy_int`).
There is no non-finite input to guard: the inputs are integers.

A table's flight law (``meta["flight"]``) is not in this export (the header
says why): the lookups take their Q-formats from the breakpoints, but the law's
inputs take the resolution and range of the vehicle's IMU and encoders, which
the table does not record; it is ``<prefix>_flight_step`` of the float C
(``surrogate.export.cflight``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from surrogate import __version__
from surrogate.crossing_table import check_table, policy_codes
from surrogate.errors import InputError
from surrogate.export._common import c_rows, c_vec, check_c_prefix
from surrogate.export.interp import Quantised, policy_midpoints, quantise

__all__ = ["IntLayout", "int_layout", "to_q", "lookup_int", "lookup_policy_int",
           "cint_sources", "files", "FRACTION_BITS"]

#: Bits of the interpolation fractions (Q15).
FRACTION_BITS = 15
_ONE = 1 << FRACTION_BITS
_MAX_FRAC_BITS = 30


def _frac_bits(bp: np.ndarray) -> int:
    top = float(np.max(np.abs(bp)))
    if top == 0.0:
        return _MAX_FRAC_BITS
    return int(min(_MAX_FRAC_BITS, max(0, np.floor(np.log2((2.0**30 - 1.0) / top)))))


def to_q(x, frac_bits: int) -> np.ndarray:
    """``round(x * 2**frac_bits)`` as int64, saturated to the int32 range.

    Examples
    --------
    >>> to_q([1.5, -0.25, 1e12], 4).tolist()
    [24, -4, 2147483647]
    """
    v = np.rint(np.asarray(x, dtype=float) * 2.0**frac_bits)
    return np.clip(v, -(2**31), 2**31 - 1).astype(np.int64)


@dataclass(frozen=True)
class IntLayout:
    """Q-format breakpoints and int16 maps of one table, with their error bounds."""

    vc_frac_bits: int
    ho_frac_bits: int
    vc_bp_q: np.ndarray  # int64 values that fit int32
    ho_bp_q: np.ndarray
    vc_mid_q: np.ndarray  # the policy's cell boundaries, in the same Q-format
    ho_mid_q: np.ndarray
    cav: Quantised
    tau: Quantised
    cav_bound_ns_mm: float  # |integer lookup - float lookup| at any finite input
    tau_bound_nm: float


def _bound(qt: Quantised, z: np.ndarray, bps) -> float:
    """Largest |integer lookup at (round(vc 2^F), round(ho 2^F)) - float lookup at (vc, ho)|.

    Table quantisation, the final rounding (half a code) and the fraction
    errors: truncation to Q15 (``2**-15``) and the input and breakpoint
    rounding (``4 delta / (w_min - 2 delta)``, ``delta`` half an LSB), each
    times the largest change of the bilinear interpolant along a fraction.
    """
    spread = float(np.max(z) - np.min(z)) + 2.0 * qt.max_error
    du = 0.0
    for bp, frac_bits in bps:
        delta = 2.0 ** -(frac_bits + 1)
        w_min = float(np.min(np.diff(bp)))
        du += 2.0**-FRACTION_BITS + 4.0 * delta / (w_min - 2.0 * delta)
    return qt.max_error + 0.5 * qt.scale + spread * du


def _check_q_axis(name: str, bp: np.ndarray, frac_bits: int) -> None:
    """Raise unless the breakpoints ``bp`` of the axis ``name`` fit the Q-format exactly enough.

    Every breakpoint must be below ``2**30`` in magnitude once scaled (the C
    differences then fit int32), and neighbours at least two Q steps apart
    (then the rounded breakpoints and midpoints interleave strictly and the
    error bound is finite).
    """
    unit = "m/s" if name == "vc_m_s" else "m"
    scaled = np.abs(bp) * 2.0**frac_bits
    if np.any(~(scaled < 2.0**30)):
        i = int(np.argmax(~(scaled < 2.0**30)))
        raise InputError(f"{name} breakpoint {bp[i]:g} {unit} (position {i}) does not fit the "
                         f"integer-only C: its Q{frac_bits} value must stay below 2**30 "
                         f"(|{name}| < {2.0**(30 - frac_bits):g} {unit}) to fit int32 without "
                         "saturating; rescale the axis or export the float C ('c') instead")
    step = 2.0**-frac_bits
    w = np.diff(bp)
    close = np.flatnonzero(~(w >= 2.0 * step))
    if close.size:
        i = int(close[0])
        raise InputError(f"{name} breakpoints {bp[i]:.17g} and {bp[i + 1]:.17g} {unit} "
                         f"(positions {i} and {i + 1}) are {w[i]:.3g} {unit} apart, closer than "
                         f"the integer-only C's Q{frac_bits} format resolves; space them at "
                         f"least {2.0 * step:.3g} {unit} (two Q{frac_bits} steps) apart or export "
                         "the float C ('c') instead")


def _check_q_cells(name: str, bp_q: np.ndarray, mid_q: np.ndarray, frac_bits: int) -> None:
    """Raise unless each Q-format midpoint lies strictly between its two breakpoints."""
    inter = np.empty(bp_q.size + mid_q.size, dtype=np.int64)
    inter[0::2], inter[1::2] = bp_q, mid_q
    bad = np.flatnonzero(np.diff(inter) <= 0)
    if bad.size:
        k = int(bad[0]) // 2
        raise InputError(f"{name} policy midpoint {k} is not strictly between breakpoints {k} "
                         f"and {k + 1} in Q{frac_bits} fixed point; space the breakpoints "
                         "further apart")


def int_layout(table) -> IntLayout:
    """The integer-only layout of ``table``.

    Raises
    ------
    InputError
        A breakpoint whose Q-format value would not fit int32 below ``2**30``,
        or two breakpoints less than two Q steps apart.
    """
    check_table(table)
    fv, fh = _frac_bits(table.vc_m_s), _frac_bits(table.ho_m)
    for name, bp, f in (("vc_m_s", table.vc_m_s, fv), ("ho_m", table.ho_m, fh)):
        _check_q_axis(name, np.asarray(bp, dtype=float), f)
    vq, hq = to_q(table.vc_m_s, fv), to_q(table.ho_m, fh)
    vm, hm = to_q(policy_midpoints(table.vc_m_s), fv), to_q(policy_midpoints(table.ho_m), fh)
    for name, q, m, f in (("vc_m_s", vq, vm, fv), ("ho_m", hq, hm, fh)):
        _check_q_cells(name, q, m, f)
    cav = table.grid("cav_ns_mm").astype(float)
    tau = table.grid("tau_nm").astype(float)
    qc, qt = quantise(cav, "cav_ns_mm values"), quantise(tau, "tau_nm values")
    bps = ((table.vc_m_s, fv), (table.ho_m, fh))
    return IntLayout(fv, fh, vq, hq, vm, hm, qc, qt, _bound(qc, cav, bps), _bound(qt, tau, bps))


def _locate_q(bp: np.ndarray, x: np.ndarray):
    n = bp.size
    x = np.asarray(x, dtype=np.int64)
    i = np.clip(np.searchsorted(bp, x, side="right") - 1, 0, n - 2)
    lo, hi = x <= bp[0], x >= bp[-1]
    i = np.where(hi, n - 2, np.where(lo, 0, i))
    dx = np.where(lo | hi, 0, x - bp[i])
    w = bp[i + 1] - bp[i]
    u = (dx << FRACTION_BITS) // w
    u = np.where(hi, _ONE, np.where(lo, 0, u))
    return i, u


def lookup_int(codes, vc_bp_q, ho_bp_q, vc_q, ho_q) -> np.ndarray:
    """The int16 code the integer-only C lookup returns at Q-format inputs (exact).

    Examples
    --------
    >>> codes = np.array([[-100, 100], [300, 500]], dtype=np.int16)
    >>> lookup_int(codes, [0, 16], [0, 16], [8, 99, -5], [8, 0, 16]).tolist()
    [200, 300, 100]
    """
    z = np.asarray(codes, dtype=np.int64) + 32768
    vb = np.asarray(vc_bp_q, dtype=np.int64)
    hb = np.asarray(ho_bp_q, dtype=np.int64)
    x, y = np.broadcast_arrays(np.asarray(vc_q, np.int64), np.asarray(ho_q, np.int64))
    i, u = _locate_q(vb, x)
    j, v = _locate_q(hb, y)
    a = z[i, j] * (_ONE - v) + z[i, j + 1] * v
    b = z[i + 1, j] * (_ONE - v) + z[i + 1, j + 1] * v
    r = a * (_ONE - u) + b * u  # < 2**46: exact in int64
    return (((r + (1 << 29)) >> 30) - 32768).astype(np.int16)


def lookup_policy_int(codes, vc_mid_q, ho_mid_q, vc_q, ho_q) -> np.ndarray:
    """The policy code the integer-only C lookup returns at Q-format inputs (exact).

    The index on each axis is the number of Q-format midpoints (``IntLayout.vc_mid_q``,
    ``IntLayout.ho_mid_q``) that are ``<=`` the input: a point on a midpoint goes up.

    Examples
    --------
    >>> lookup_policy_int([[1, 0], [0, 1]], [8], [8], [7, 8, 99], [8, 0, 8]).tolist()
    [0, 0, 1]
    """
    z = np.asarray(codes, dtype=int)
    x, y = np.broadcast_arrays(np.asarray(vc_q, np.int64), np.asarray(ho_q, np.int64))
    i = np.searchsorted(np.asarray(vc_mid_q, np.int64), x, side="right")
    j = np.searchsorted(np.asarray(ho_mid_q, np.int64), y, side="right")
    return z[i, j]


def _int32(x) -> str:
    return f"INT32_C({int(x)})"


def cint_sources(table, prefix: str = "crossing") -> tuple[str, str]:
    """Header and source text of ``<prefix>_table_int.h`` and ``<prefix>_table_int.c``."""
    check_c_prefix(prefix, "C symbol")
    L = int_layout(table)
    P, U = prefix, prefix.upper()
    h = _header(table, L, P, U)
    c = _source_data(table, L, P, U) + _source_lookups(P, U) + _source_policy(P, U)
    return h, c


def _flight_note(table, P: str) -> str:
    """The header's note on the table's flight law ("" without one)."""
    if table.meta.get("flight") is None:
        return ""
    return f"""/*
 * Flight law: not in this integer-only export. The lookups take their
 * Q-formats from the table's breakpoints; the law has no breakpoints: its six
 * inputs (pitch, pitch rate, specific force, two wheel speeds) take the
 * resolution and range of the vehicle's IMU and encoders, which the table
 * does not record, and its saturation follows the motor line beyond the
 * no-load speed with gains spanning decades. A Q-format per input chosen
 * here would fix the law's resolution and range without those sensors. The
 * law is {P}_flight_step in {P}_table.c (the float export, single
 * precision: Cortex-M4F, or soft float on a part without an FPU).
 */
"""


def _header(table, L: IntLayout, P: str, U: str) -> str:
    guard = f"{U}_TABLE_INT_H"
    return f"""/*
 * {P}_table_int.h: integer-only lookup of the optimal front damping c_AV and
 * wheel torque tau over vehicle speed vc and obstacle height hO. No float or
 * double operation: builds for FPU-less parts without soft-float routines.
 *
 * Generated by surrogate {__version__}. Do not edit: regenerate with
 * 'surrogate export TABLE.csv --format cint'.
 *
 * Inputs (int32, Q-format):
 *   vc_q = round(vc_m_s * 2^{U}_INT_VC_FRAC_BITS)   ({L.vc_frac_bits} fractional bits)
 *   ho_q = round(ho_m * 2^{U}_INT_HO_FRAC_BITS)     ({L.ho_frac_bits} fractional bits)
 * Each input is clamped to its breakpoint range; fractions are Q15; the
 * bilinear interpolation is exact in 32-bit integers and rounded once (no
 * 64-bit division or multiplication routine; the same steps for any input).
 * Result: an int16 code q with
 *   c_AV (N s/mm) = {U}_CAV_INT_OFFSET + {U}_CAV_INT_SCALE * q
 *   tau (N m)     = {U}_TAU_INT_OFFSET + {U}_TAU_INT_SCALE * q
 * Largest difference from the float lookup at (vc_m_s, ho_m), input rounding
 * included: {U}_CAV_INT_MAX_ERROR N s/mm and {U}_TAU_INT_MAX_ERROR N m.
 * {P}_policy_int: 1 constant tau, 0 hold-speed, the value of the nearest
 * breakpoint cell on each axis: the index is the number of Q-format midpoints
 * {P}_int_vc_mid[k] = round((bp[k] + bp[k+1]) / 2 * 2^F) that are <= the
 * input, so a point on a midpoint goes up.
 */
{_flight_note(table, P)}#ifndef {guard}
#define {guard}

#include <stdint.h>

#ifdef __cplusplus
extern "C" {{
#endif

#define {U}_INT_N_VC {table.vc_m_s.size}u
#define {U}_INT_N_HO {table.ho_m.size}u
#define {U}_INT_VC_FRAC_BITS {L.vc_frac_bits}
#define {U}_INT_HO_FRAC_BITS {L.ho_frac_bits}
/* Scaling constants (for the caller's conversion; not used by the lookup). */
#define {U}_CAV_INT_SCALE {L.cav.scale:.9g}
#define {U}_CAV_INT_OFFSET {L.cav.offset:.9g}
#define {U}_TAU_INT_SCALE {L.tau.scale:.9g}
#define {U}_TAU_INT_OFFSET {L.tau.offset:.9g}
#define {U}_CAV_INT_MAX_ERROR {L.cav_bound_ns_mm:.6g}
#define {U}_TAU_INT_MAX_ERROR {L.tau_bound_nm:.6g}

extern const int32_t {P}_int_vc_bp[{U}_INT_N_VC];
extern const int32_t {P}_int_ho_bp[{U}_INT_N_HO];
extern const int32_t {P}_int_vc_mid[{U}_INT_N_VC - 1u];
extern const int32_t {P}_int_ho_mid[{U}_INT_N_HO - 1u];
extern const int16_t {P}_int_cav[{U}_INT_N_VC][{U}_INT_N_HO];
extern const int16_t {P}_int_tau[{U}_INT_N_VC][{U}_INT_N_HO];
extern const uint8_t {P}_int_policy[{U}_INT_N_VC][{U}_INT_N_HO];

/* c_AV code at Q-format speed vc_q and obstacle height ho_q. */
int16_t {P}_cav_int(int32_t vc_q, int32_t ho_q);
/* tau code at Q-format speed vc_q and obstacle height ho_q. */
int16_t {P}_tau_int(int32_t vc_q, int32_t ho_q);
/* Torque policy (1 constant tau, 0 hold-speed) of the nearest breakpoint cell. */
int {P}_policy_int(int32_t vc_q, int32_t ho_q);

#ifdef __cplusplus
}}
#endif

#endif /* {guard} */
"""


def _source_data(table, L: IntLayout, P: str, U: str) -> str:
    return f"""/* {P}_table_int.c: data and integer-only lookups of {P}_table_int.h. */
#include "{P}_table_int.h"

const int32_t {P}_int_vc_bp[{U}_INT_N_VC] = {{
{c_vec(L.vc_bp_q, _int32, per_line=6)}
}};

const int32_t {P}_int_ho_bp[{U}_INT_N_HO] = {{
{c_vec(L.ho_bp_q, _int32, per_line=6)}
}};

const int32_t {P}_int_vc_mid[{U}_INT_N_VC - 1u] = {{
{c_vec(L.vc_mid_q, _int32, per_line=6)}
}};

const int32_t {P}_int_ho_mid[{U}_INT_N_HO - 1u] = {{
{c_vec(L.ho_mid_q, _int32, per_line=6)}
}};

const int16_t {P}_int_cav[{U}_INT_N_VC][{U}_INT_N_HO] = {{
{c_rows(L.cav.q, lambda v: str(int(v)), per_line=12)}
}};

const int16_t {P}_int_tau[{U}_INT_N_VC][{U}_INT_N_HO] = {{
{c_rows(L.tau.q, lambda v: str(int(v)), per_line=12)}
}};

const uint8_t {P}_int_policy[{U}_INT_N_VC][{U}_INT_N_HO] = {{
{c_rows(policy_codes(table), lambda b: f"{int(b)}u", per_line=16)}
}};
"""


def _source_lookups(P: str, U: str) -> str:
    return f"""
/* Cell index i (0 <= i <= n - 2) of x, its offset dx = x - bp[i] and width. */
static uint32_t {P}_int_locate(const int32_t *bp, uint32_t n, int32_t x, uint32_t *dx,
                               uint32_t *w)
{{
    uint32_t lo = 0u;
    uint32_t hi = n - 1u;
    if (x <= bp[0]) {{
        *dx = 0u;
        *w = 1u;
        return 0u;
    }}
    if (x >= bp[n - 1u]) {{
        *dx = 1u;
        *w = 1u;
        return n - 2u;
    }}
    while (hi - lo > 1u) {{ /* invariant: bp[lo] <= x < bp[hi] */
        uint32_t mid = lo + (hi - lo) / 2u;
        if (bp[mid] <= x) {{
            lo = mid;
        }} else {{
            hi = mid;
        }}
    }}
    /* |bp| < 2^30, so both differences fit */
    *dx = (uint32_t)(x - bp[lo]);
    *w = (uint32_t)(bp[lo + 1u] - bp[lo]);
    return lo;
}}

/* Q15 fraction floor(dx 2^15 / w) (0 <= dx <= w, 1 <= w < 2^31): restoring
 * binary long division in 32 bits, the same 16 steps for every input (no
 * 64-bit division routine, no data-dependent loop count). */
static uint32_t {P}_int_frac(uint32_t dx, uint32_t w)
{{
    uint32_t ge = (uint32_t)(dx >= w);
    uint32_t q = ge;
    uint32_t rem = dx - (w & (0u - ge)); /* rem < w */
    uint32_t k;
    for (k = 0u; k < {FRACTION_BITS}u; ++k) {{
        rem <<= 1; /* rem < 2 w < 2^32 */
        ge = (uint32_t)(rem >= w);
        q = (q << 1) | ge;
        rem -= w & (0u - ge);
    }}
    return q;
}}

/* The int16 code floor((a (2^15 - u) + b u + 2^29) / 2^30) - 32768 of the
 * blend of a, b <= 65535 2^15 at u <= 2^15, in 32-bit integers: with a =
 * 2^15 ah + al and b = 2^15 bh + bl (al, bl < 2^15), the blend is 2^15 hi +
 * lo, hi = ah (2^15 - u) + bh u < 2^31 and lo = al (2^15 - u) + bl u < 2^30,
 * and the code is floor((hi + floor((lo + 2^29) / 2^15)) / 2^15) - 32768. */
static int16_t {P}_int_round(uint32_t a, uint32_t b, uint32_t u)
{{
    uint32_t hi = (a >> 15) * (32768u - u) + (b >> 15) * u;
    uint32_t lo = (a & 32767u) * (32768u - u) + (b & 32767u) * u;
    uint32_t s = hi + ((lo + (UINT32_C(1) << 29)) >> 15); /* < 2^31 + 2^16 */
    return (int16_t)((int32_t)(s >> 15) - 32768);
}}

static int16_t {P}_int_bilinear(const int16_t z[{U}_INT_N_VC][{U}_INT_N_HO], int32_t vc_q,
                                int32_t ho_q)
{{
    uint32_t dx;
    uint32_t w;
    uint32_t i = {P}_int_locate({P}_int_vc_bp, {U}_INT_N_VC, vc_q, &dx, &w);
    uint32_t u = {P}_int_frac(dx, w);
    uint32_t j = {P}_int_locate({P}_int_ho_bp, {U}_INT_N_HO, ho_q, &dx, &w);
    uint32_t v = {P}_int_frac(dx, w);
    /* codes biased to 1..65535: every product below is unsigned and exact */
    uint32_t c00 = (uint32_t)((int32_t)z[i][j] + 32768);
    uint32_t c01 = (uint32_t)((int32_t)z[i][j + 1u] + 32768);
    uint32_t c10 = (uint32_t)((int32_t)z[i + 1u][j] + 32768);
    uint32_t c11 = (uint32_t)((int32_t)z[i + 1u][j + 1u] + 32768);
    uint32_t a = c00 * (32768u - v) + c01 * v; /* < 2^31 */
    uint32_t b = c10 * (32768u - v) + c11 * v;
    return {P}_int_round(a, b, u);
}}

int16_t {P}_cav_int(int32_t vc_q, int32_t ho_q)
{{
    return {P}_int_bilinear({P}_int_cav, vc_q, ho_q);
}}

int16_t {P}_tau_int(int32_t vc_q, int32_t ho_q)
{{
    return {P}_int_bilinear({P}_int_tau, vc_q, ho_q);
}}
"""


def _source_policy(P: str, U: str) -> str:
    return f"""
/* Number of the n midpoints mid[] (increasing) that are <= x: the cell of x. */
static uint32_t {P}_int_cell(const int32_t *mid, uint32_t n, int32_t x)
{{
    uint32_t lo = 0u;
    uint32_t hi = n;
    while (lo < hi) {{ /* invariant: mid[k] <= x for k < lo, mid[k] > x for k >= hi */
        uint32_t k = lo + (hi - lo) / 2u;
        if (mid[k] <= x) {{
            lo = k + 1u;
        }} else {{
            hi = k;
        }}
    }}
    return lo;
}}

int {P}_policy_int(int32_t vc_q, int32_t ho_q)
{{
    return (int){P}_int_policy[{P}_int_cell({P}_int_vc_mid, {U}_INT_N_VC - 1u, vc_q)]
                              [{P}_int_cell({P}_int_ho_mid, {U}_INT_N_HO - 1u, ho_q)];
}}
"""


def files(table, prefix: str = "crossing", *, addresses=None, fits=None) -> dict[str, str]:
    """File name -> text of the ``cint`` format."""
    h, c = cint_sources(table, prefix)
    return {f"{prefix}_table_int.h": h, f"{prefix}_table_int.c": c}
