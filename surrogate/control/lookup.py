"""The crossing table's lookup as the vehicle computes it, in single precision.

:class:`TableLookup` gives the decision the vehicle's controller takes from a
table at a point ``(vc_m_s, ho_m)`` (always in that order): c_AV (N s/mm),
the torque policy (constant torque or hold-speed) and the constant torque τ
(N m). It computes exactly what the exported C computes:

- **c_AV and τ** follow ``<prefix>_cav`` and ``<prefix>_tau`` of the C export
  operation by operation in float32: each input is converted to float32,
  clamped to its breakpoints, located by bisection (``bp[lo] <= x``) and
  interpolated bilinearly, every intermediate rounded to float32. The float64
  reference :func:`surrogate.export.lookup` differs from them by
  single-precision rounding only.
- **The policy** of a point is the code of the breakpoint cell nearest to it on
  each axis. The cell boundaries are the midpoints ``mid[k] = (bp[k] +
  bp[k+1]) / 2``, computed in double and stored in float32; the input,
  converted to float32, goes to cell ``k + 1`` when it is ``>= mid[k]`` (a tie
  goes up): the index is the number of midpoints ``<=`` the input. A table
  without a ``torque_policy`` column applies its τ everywhere (constant torque).
- **A non-finite input** (after the conversion to float32) in either
  coordinate gives the table's fallbacks: its fallback c_AV, its fallback τ
  and its policy fallback code.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from surrogate.crossing_table import (
    POLICY_CONSTANT,
    POLICY_HOLD,
    fallbacks,
    policy_codes,
    policy_fallback,
    policy_midpoints,
)

__all__ = ["Decision", "TableLookup", "POLICY_CONSTANT", "POLICY_HOLD", "table_fallbacks"]

f32 = np.float32


def table_fallbacks(table) -> tuple[np.ndarray, float, float, int]:
    """The table's policy codes and its fallbacks.

    Returns
    -------
    codes : ndarray of int, (len(vc), len(ho))
        1 constant torque, 0 hold-speed.
    cav_ns_mm, tau_nm : float
        c_AV and τ returned for a non-finite input.
    policy : int
        Policy code returned for a non-finite input.
    """
    cav, tau = fallbacks(table)
    return policy_codes(table), cav, tau, int(policy_fallback(table))


@dataclass(frozen=True)
class Decision:
    """The settings chosen at detection: c_AV, and τ (None: hold speed)."""

    cav_ns_mm: float
    tau_nm: float | None

    @property
    def policy(self) -> str:
        """``"hold-speed"`` without a τ, else ``"constant"``."""
        return POLICY_HOLD if self.tau_nm is None else POLICY_CONSTANT


def _locate32(bp: np.ndarray, x: np.float32) -> tuple[int, np.float32]:
    n = bp.size
    if x <= bp[0]:
        return 0, f32(0.0)
    if x >= bp[n - 1]:
        return n - 2, f32(1.0)
    lo, hi = 0, n - 1
    while hi - lo > 1:
        mid = lo + (hi - lo) // 2
        if bp[mid] <= x:
            lo = mid
        else:
            hi = mid
    return lo, f32(f32(x - bp[lo]) / f32(bp[lo + 1] - bp[lo]))


def _bilinear32(z, i, j, u, v) -> np.float32:
    z00, z01, z10, z11 = z[i, j], z[i, j + 1], z[i + 1, j], z[i + 1, j + 1]
    a = f32(z00 + f32(f32(z01 - z00) * v))
    b = f32(z10 + f32(f32(z11 - z10) * v))
    return f32(a + f32(f32(b - a) * u))


def _midpoints32(bp) -> np.ndarray:
    return policy_midpoints(bp).astype(f32)


class TableLookup:
    """Decisions from a :class:`~surrogate.optimise.table.CrossingTable`.

    Examples
    --------
    >>> from surrogate.optimise import OptimiseConfig, demo_fits, optimise_table
    >>> from surrogate.optimise.config import GridConfig
    >>> t = optimise_table(demo_fits(), OptimiseConfig(grid=GridConfig(
    ...     vc_m_s=(3.0, 15.0), ho_pct_wr=(25.0, 100.0))))
    >>> look = TableLookup(t)
    >>> d = look.decide(8.0, 0.04)
    >>> 0.4 <= d.cav_ns_mm <= 6.4, d.policy  # fits without torque data: hold speed
    (True, 'hold-speed')
    >>> look.decide(float("nan"), 0.04) == look.fallback
    True
    """

    def __init__(self, table):
        self.vc_bp = np.asarray(table.vc_m_s, f32)
        self.ho_bp = np.asarray(table.ho_m, f32)
        self.vc_mid = _midpoints32(table.vc_m_s)
        self.ho_mid = _midpoints32(table.ho_m)
        self.cav = table.grid("cav_ns_mm").astype(f32)
        self.tau = table.grid("tau_nm").astype(f32)
        codes, cav_fb, tau_fb, policy_fb = table_fallbacks(table)
        self.codes = np.asarray(codes, int)
        self.cav_fallback, self.tau_fallback = float(f32(cav_fb)), float(f32(tau_fb))
        self.policy_fallback = policy_fb

    @property
    def fallback(self) -> Decision:
        """The decision at a non-finite input."""
        return Decision(self.cav_fallback, self.tau_fallback if self.policy_fallback else None)

    def cav_ns_mm(self, vc_m_s: float, ho_m: float) -> float:
        """c_AV as ``<prefix>_cav(vc_m_s, ho_m)`` computes it."""
        return self._interp(self.cav, vc_m_s, ho_m, self.cav_fallback)

    def tau_nm(self, vc_m_s: float, ho_m: float) -> float:
        """τ as ``<prefix>_tau(vc_m_s, ho_m)`` computes it."""
        return self._interp(self.tau, vc_m_s, ho_m, self.tau_fallback)

    def policy(self, vc_m_s: float, ho_m: float) -> int:
        """The policy code as ``<prefix>_policy(vc_m_s, ho_m)`` computes it (1 constant τ).

        Examples
        --------
        >>> look = object.__new__(TableLookup)
        >>> look.vc_mid, look.ho_mid = _midpoints32([0.0, 1.0]), _midpoints32([0.0, 2.0])
        >>> look.codes, look.policy_fallback = np.array([[1, 0], [0, 1]]), 0
        >>> [look.policy(v, h) for v, h in ((0.5, 0.0), (0.49, 1.0), (0.5, 1.0), (0.2, 0.99))]
        [0, 0, 1, 1]
        >>> look.policy(float("inf"), 0.0), look.policy(0.0, float("nan"))
        (0, 0)
        """
        x, y = f32(vc_m_s), f32(ho_m)
        if not (math.isfinite(x) and math.isfinite(y)):
            return self.policy_fallback
        i = int(np.count_nonzero(self.vc_mid <= x))
        j = int(np.count_nonzero(self.ho_mid <= y))
        return int(self.codes[i, j])

    def constant_torque(self, vc_m_s: float, ho_m: float) -> bool:
        """Whether the policy at the point is a constant torque (else hold-speed)."""
        return self.policy(vc_m_s, ho_m) != 0

    def _interp(self, z, vc_m_s, ho_m, fallback) -> float:
        x, y = f32(vc_m_s), f32(ho_m)
        if not (math.isfinite(x) and math.isfinite(y)):
            return fallback
        i, u = _locate32(self.vc_bp, x)
        j, v = _locate32(self.ho_bp, y)
        return float(_bilinear32(z, i, j, u, v))

    def decide(self, vc_m_s: float, ho_m: float) -> Decision:
        """c_AV and the torque policy at ``(vc_m_s, ho_m)``: τ, or None to hold speed."""
        cav = self.cav_ns_mm(vc_m_s, ho_m)
        if not self.constant_torque(vc_m_s, ho_m):
            return Decision(cav, None)
        return Decision(cav, self.tau_nm(vc_m_s, ho_m))
