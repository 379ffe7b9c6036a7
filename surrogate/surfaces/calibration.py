"""Intervals calibrated on the closed loop: split-conformal factors of the CV+ intervals.

The CV+ intervals of the decision models (:mod:`surrogate.surfaces.decision`)
are exchangeable with the DoE's trials: a trial held out of a fold is another
trial at a fitted height. The closed loop is not such a trial. Its points lie
between the fitted heights, where the surfaces interpolate; the damping is set
at the detection, through the damper's lag; the decision comes from a lookup.
A 95 % CV+ interval can then cover far fewer than 95 % of the closed-loop
outcomes (the ΔEc of the paper study: about 60 %).

A :class:`Calibration` rescales them with split conformal prediction (Vovk et
al. 2005; Lei et al. 2018, "Distribution-free predictive inference for
regression", the locally weighted form), the closed-loop points of earlier
verifications being the calibration set. A CV+ interval ``[lo, hi]`` of
centre ``c`` and half-width ``w`` gives each calibration outcome ``y`` the
score ``r = |y - c| / w`` (``r <= 1``: covered). The factor at level ``1 - a``
is the ``ceil((n + 1)(1 - a))``-th smallest of the ``n`` scores, and the
calibrated interval is ``c +- factor w``: for a new closed-loop point
exchangeable with the calibration points it covers the outcome with
probability at least ``1 - a`` (and below ``1 - a + 1/(n + 1)`` without ties).

The factors are per base metric, per level of
:data:`~surrogate.surfaces.decision.CONFORMAL_LEVELS` and per band of hO
between consecutive fitted heights (:func:`~surrogate.checks.height_band`'s, a
point at an interior height in the band below it): a band's own factor where it holds at
least :data:`MIN_BAND_POINTS` calibration points and enough of them for the
level (``ceil((n + 1)(1 - a)) <= n``), else the factor of all the points;
with too few points even for that, the interval stays as CV+ gives it
(factor 1, recorded as such).
"""

from __future__ import annotations

import math

import numpy as np

from surrogate.checks import height_band
from surrogate.errors import InputError

__all__ = ["MIN_BAND_POINTS", "Calibration", "conformal_factor", "scores_of"]

#: Fewest calibration points for a band's own factor.
MIN_BAND_POINTS = 20


def conformal_factor(scores, level: float) -> float:
    """Split-conformal quantile of the scores: the ``ceil((n + 1) level)``-th smallest.

    NaN scores are dropped; ``nan`` when too few remain for the level.

    Examples
    --------
    >>> conformal_factor([0.5, 1.0, 1.5, 2.0], 0.75)  # ceil(5 x 0.75) = 4th smallest
    2.0
    >>> conformal_factor([0.5, 1.0], 0.95)
    nan
    """
    r = np.sort(np.asarray(scores, float))
    r = r[np.isfinite(r)]
    k = math.ceil((r.size + 1) * float(level))
    if r.size == 0 or k > r.size:
        return math.nan
    return float(r[k - 1])


class Calibration:
    """Closed-loop factors of the CV+ intervals, per metric, level and band of hO.

    Parameters
    ----------
    edges_m : sequence of float
        Band edges: the fitted heights (m), increasing.
    factors : dict
        ``{metric: {level (str): {"all": float, "bands": [float or None per band]}}}``.
    n : dict
        ``{metric: {"all": int, "bands": [int per band]}}``: calibration points.

    Examples
    --------
    >>> cal = Calibration.fit({"m": [0.5, 1.5, 2.0, 1.0] * 10}, {"m": [0.03] * 40},
    ...                       [0.0, 0.05, 0.1], levels=(0.95,))
    >>> float(cal.factor("m", 0.95, [0.02, 0.07])[0])
    2.0
    """

    def __init__(self, edges_m, factors: dict, n: dict):
        self.edges_m = np.asarray(edges_m, float)
        self.factors = factors
        self.n = n

    @classmethod
    def fit(cls, scores: dict, ho_m: dict, edges_m, levels) -> Calibration:
        """Factors from the scores ``|y - c| / w`` of the calibration points.

        Parameters
        ----------
        scores, ho_m : dict
            ``{metric: {level: array}}`` (or ``{metric: array}``, one for every level)
            and ``{metric: array}``: each point's score and height.
        edges_m : sequence of float
        levels : sequence of float
        """
        edges = np.asarray(edges_m, float)
        factors, counts = {}, {}
        for m, by_level in scores.items():
            h = np.asarray(ho_m[m], float)
            band = height_band(h, edges, clip=True)
            factors[m] = {}
            for lv in levels:
                r = np.asarray(by_level[lv] if isinstance(by_level, dict) else by_level, float)
                if r.shape != h.shape:
                    raise InputError(f"calibration of {m}: {r.size} scores for {h.size} "
                                     "heights; give one score per point")
                ok = np.isfinite(r)
                whole = conformal_factor(r, lv)
                bands = []
                for b in range(max(edges.size - 1, 1)):
                    sel = ok & (band == b)
                    f = conformal_factor(r[sel], lv) if sel.sum() >= MIN_BAND_POINTS else math.nan
                    bands.append(None if math.isnan(f) else f)
                factors[m][f"{lv:g}"] = {"all": None if math.isnan(whole) else whole,
                                         "bands": bands}
            # the points scored at some level (a level the data cannot reach scores none)
            seen = np.zeros(h.size, bool)
            for lv in levels:
                seen |= np.isfinite(np.asarray(by_level[lv] if isinstance(by_level, dict)
                                               else by_level, float))
            counts[m] = {"all": int(seen.sum()),
                         "bands": [int((seen & (band == b)).sum())
                                   for b in range(max(edges.size - 1, 1))]}
        return cls(edges, factors, counts)

    def factor(self, metric: str, level: float, ho_m) -> np.ndarray:
        """The factor at each height (1 where the metric or level is not calibrated)."""
        h = np.atleast_1d(np.asarray(ho_m, float))
        per = self.factors.get(metric, {}).get(f"{float(level):g}")
        if per is None:
            return np.ones(h.size)
        whole = 1.0 if per["all"] is None else float(per["all"])
        bands = np.array([whole if f is None else float(f) for f in per["bands"]])
        return bands[np.minimum(height_band(h, self.edges_m, clip=True), bands.size - 1)]

    def apply(self, metric: str, level: float, ho_m, lo, hi):
        """The calibrated interval ``c +- factor w`` of a CV+ interval ``[lo, hi]``."""
        lo, hi = np.asarray(lo, float), np.asarray(hi, float)
        c, w = 0.5 * (lo + hi), 0.5 * (hi - lo)
        f = self.factor(metric, level, ho_m)
        return c - f * w, c + f * w

    def to_dict(self) -> dict:
        return {"method": "split conformal, locally weighted (|y - c| / w of the CV+ interval)",
                "edges_m": [float(e) for e in self.edges_m], "factors": self.factors,
                "n": self.n}

    @classmethod
    def from_dict(cls, payload: dict) -> Calibration:
        return cls(payload["edges_m"], payload["factors"], payload["n"])


def scores_of(y, lo, hi) -> np.ndarray:
    """Each outcome's score ``|y - c| / w`` against its interval (NaN where undefined)."""
    y, lo, hi = (np.asarray(a, float) for a in (y, lo, hi))
    c, w = 0.5 * (lo + hi), 0.5 * (hi - lo)
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.abs(y - c) / w
    return np.where(np.isfinite(r) & (w > 0), r, np.nan)
