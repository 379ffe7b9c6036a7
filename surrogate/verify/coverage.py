"""Are the surrogates' 95 % intervals right? Their coverage at the closed-loop points.

At every verification point the fits' interval of each predicted metric
(the same surrogate as the prediction error's:
:func:`~surrogate.verify.prediction.metric_name`, its τ-aware one under a
constant torque; the interval kind the table's robust rules used,
``meta["interval_kind"]``, else the conformal interval where the fits hold it,
else the observation interval) is written beside the point (``{m}_lo``,
``{m}_hi``). The coverage is the fraction of simulated outcomes inside
``[lo, hi]``, with its Wilson 95 % interval, over the points where the
prediction error is compared (the simulations that ran; the landing pitch's
where the vehicle landed on its wheels): overall and between each pair of fitted
heights. A 95 % interval that is right covers about 95 % of the outcomes;
``in_range`` says whether the coverage lies in
:data:`~surrogate.checks.COVERAGE_RANGE`, [0.90, 0.99] (None below
:data:`~surrogate.checks.COVERAGE_MIN_POINTS` points, 20, too few to tell).
"""

from __future__ import annotations

import math

import numpy as np

from surrogate.checks import COVERAGE_MIN_POINTS, COVERAGE_RANGE
from surrogate.errors import InputError
from surrogate.surfaces.interval_kind import resolve_interval_kind
from surrogate.verify.intervals import wilson_interval
from surrogate.verify.prediction import height_bands, metric_name

__all__ = ["conformal_intervals", "coverage_lines", "coverage_stats", "interval_coverage",
           "predict_intervals", "verify_interval_kind"]


def verify_interval_kind(fits, table) -> str:
    """The interval kind checked: the table's (``meta["interval_kind"]``), else ``"auto"``'s."""
    meta = getattr(table, "meta", None) or {}
    return resolve_interval_kind(fits, meta.get("interval_kind") or "auto",
                                 option="the table's meta interval_kind")


def predict_intervals(fits, vc, ho, cav, tau, metrics, kind: str, level: float = 0.95):
    """``{m: (lo, hi)}``: the fits' interval of each metric at the points (NaN where the
    fits hold no surrogate of it or no interval of it, or a hold-speed point meets a
    surrogate of τ)."""
    out = {}
    for m in metrics:
        try:
            out[m] = _intervals_of(fits, m, vc, ho, cav, tau, kind, level)
        except InputError:  # fits without the residual statistics of this surrogate
            out[m] = (np.full(len(vc), math.nan), np.full(len(vc), math.nan))
    return out


def _intervals_of(fits, m, vc, ho, cav, tau, kind, level):
    decision = getattr(fits, "decision", None)
    if kind == "conformal" and decision is not None:
        return conformal_intervals(fits, decision, m, vc, ho, cav, tau, level)
    lo, hi = np.full(len(vc), math.nan), np.full(len(vc), math.nan)
    for k, (v, h, c, t) in enumerate(zip(vc, ho, cav, tau, strict=True)):
        name = metric_name(fits, m, math.isfinite(t))
        if name is None:
            continue
        cols = {"vc_m_s": v, "cav_ns_mm": c, "tau_nm": t}
        if any(not math.isfinite(cols[n]) for n in fits.variables(name)):
            continue
        X = [[cols[n] for n in fits.variables(name)]]
        a, b = fits.predict_interval(name, float(h), X, level=level, kind=kind)
        lo[k], hi[k] = float(np.asarray(a)[0]), float(np.asarray(b)[0])
    return lo, hi


def conformal_intervals(fits, decision, m, vc, ho, cav, tau, level):
    """The conformal intervals of ``decision`` (the fits' own, or a view of it) at all the
    points, in two calls (hold-speed points, constant-torque points: tau NaN or not); the
    surrogate of each is ``metric_name``'s."""
    vc, ho, cav, tau = (np.asarray(a, float) for a in (vc, ho, cav, tau))
    lo, hi = np.full(vc.size, math.nan), np.full(vc.size, math.nan)
    const = np.isfinite(tau)
    for is_const, mask in ((False, ~const), (True, const)):
        name = metric_name(fits, m, is_const)
        if name is None or not mask.any():
            continue
        X = np.column_stack([vc, cav, tau] if name.endswith("@tau") else [vc, cav])[mask]
        lo[mask], hi[mask] = decision.predict_interval(name, ho[mask], X, level)
    return lo, hi


def coverage_stats(y, lo, hi) -> dict:
    """Coverage of ``[lo, hi]`` over the points where ``y``, ``lo`` and ``hi`` are finite.

    Returns
    -------
    dict
        ``coverage`` (fraction of ``y`` inside the closed interval), its Wilson 95 %
        interval ``coverage_lo``, ``coverage_hi``, ``mean_width``, ``n`` and
        ``in_range`` (coverage in :data:`~surrogate.checks.COVERAGE_RANGE`; None below
        :data:`~surrogate.checks.COVERAGE_MIN_POINTS` points).

    Examples
    --------
    >>> d = coverage_stats([0.0, 1.0, 5.0], [-1.0, 0.0, 0.0], [1.0, 2.0, 2.0])
    >>> d["coverage"], d["n"], d["mean_width"], d["in_range"]
    (0.6666666666666666, 3, 2.0, None)
    """
    y, lo, hi = (np.asarray(a, float) for a in (y, lo, hi))
    keep = np.isfinite(y) & np.isfinite(lo) & np.isfinite(hi)
    y, lo, hi = y[keep], lo[keep], hi[keep]
    n = int(y.size)
    k = int(((y >= lo) & (y <= hi)).sum())
    c_lo, c_hi = wilson_interval(k, n)
    cov = k / n if n else math.nan
    return {"coverage": cov, "coverage_lo": c_lo, "coverage_hi": c_hi,
            "mean_width": float((hi - lo).mean()) if n else math.nan, "n": n,
            "in_range": (bool(COVERAGE_RANGE[0] <= cov <= COVERAGE_RANGE[1])
                         if n >= COVERAGE_MIN_POINTS else None)}


def interval_coverage(df, intervals, compared, levels_m, wheel_radius_m, kind: str,
                      level: float = 0.95) -> dict:
    """Coverage of each metric's interval at the points of ``df`` (columns ``{m}_lo``,
    ``{m}_hi`` added to it).

    Parameters
    ----------
    df : pandas.DataFrame
        The simulated points (``ho_m`` and every metric of ``intervals``).
    intervals : dict
        ``{m: (lo, hi)}`` per point (:func:`predict_intervals`).
    compared : dict
        ``{m: mask}``: the points where metric ``m`` is compared
        (:func:`~surrogate.verify.prediction.prediction_errors`).
    levels_m : array-like
        The fitted heights; the bands lie between neighbours.
    wheel_radius_m : float
        The unit of the bands' names.
    kind, level :
        The interval's kind and level, recorded.

    Returns
    -------
    dict
        ``kind``, ``level``, ``range`` (:data:`~surrogate.checks.COVERAGE_RANGE`), ``metrics``
        (``{m: coverage_stats}``) and ``by_band`` (``{band: {m: coverage_stats}}``).
    """
    for m, (lo, hi) in intervals.items():
        df[f"{m}_lo"] = lo
        df[f"{m}_hi"] = hi

    def stats(m, mask):
        sel = np.asarray(compared[m], bool) & mask
        lo, hi = intervals[m]
        return coverage_stats(df[m].to_numpy(float)[sel], np.asarray(lo)[sel],
                              np.asarray(hi)[sel])

    every = np.ones(len(df), bool)
    bands = height_bands(df["ho_m"], np.asarray(levels_m, float), wheel_radius_m)
    return {"kind": kind, "level": float(level), "range": list(COVERAGE_RANGE),
            "metrics": {m: stats(m, every) for m in intervals},
            "by_band": {b: {m: stats(m, mask) for m in intervals} for b, mask in bands.items()}}


def coverage_lines(cov: dict) -> list[str]:
    """The printed summary's lines of :func:`interval_coverage`'s result."""
    def one(d):
        flag = {True: "", False: " OUTSIDE 90-99%", None: ""}[d["in_range"]]
        if not d["n"]:
            return "n 0"
        return (f"{100 * d['coverage']:.1f}% [{100 * d['coverage_lo']:.1f}, "
                f"{100 * d['coverage_hi']:.1f}], mean width {d['mean_width']:.4g}, "
                f"n {d['n']}{flag}")

    lines = [f"  coverage of the {100 * cov['level']:g}% {cov['kind']} intervals (right: "
             "90-99% of the outcomes inside):"]
    lines += [f"    {m:36s} {one(d)}" for m, d in cov["metrics"].items()]
    for band, per in cov["by_band"].items():
        lines += [f"    {m + ' at ' + band:36s} {one(d)}" for m, d in per.items() if d["n"]]
    return lines
