"""The surrogates' closed-loop prediction error: in all and between each pair of fitted heights."""

from __future__ import annotations

import math

import numpy as np

from surrogate.checks import height_band
from surrogate.export import lookup
from surrogate.verify.frames import LANDING
from surrogate.verify.intervals import bootstrap_mean_interval

__all__ = ["predict", "prediction_errors", "error_by_band", "height_bands", "metric_name"]


def metric_name(fits, m, constant):
    """The fitted surrogate of metric ``m`` (its τ-aware one under a constant torque), or None."""
    names = fits.metrics
    names = set(names() if callable(names) else names)
    if constant and f"{m}@tau" in names:
        return f"{m}@tau"
    if m in names:
        return m
    return None


def predict(fits, table, vc, ho, cav, tau, metrics):
    """(predictions, source) at the points: from the fits, else from the table's columns."""
    pred = {}
    if fits is not None:
        for m in metrics:
            vals = []
            for v, h, c, t in zip(vc, ho, cav, tau, strict=True):
                const = math.isfinite(t)
                name = metric_name(fits, m, const)
                if name is None:
                    vals.append(math.nan)
                    continue
                cols = {"vc_m_s": v, "cav_ns_mm": c, "tau_nm": t}
                if any(not math.isfinite(cols[k]) for k in fits.variables(name)):
                    vals.append(math.nan)  # a hold-speed decision and a surrogate of τ
                    continue
                X = [[cols[k] for k in fits.variables(name)]]
                vals.append(float(np.asarray(fits.predict(name, float(h), X))[0]))
            pred[m] = np.array(vals)
        return pred, "fits"
    for m in metrics:
        if m in table.frame.columns:
            pred[m] = lookup(table.grid(m).astype(float), table.vc_m_s, table.ho_m, vc, ho, 0.0)
    return pred, "table"


def _relative_error(actual, predicted) -> float:
    """Mean absolute error over mean absolute actual value (NaN without points)."""
    keep = np.isfinite(actual) & np.isfinite(predicted)
    if not keep.any():
        return math.nan
    return float(np.abs(actual[keep] - predicted[keep]).mean()
                 / max(float(np.abs(actual[keep]).mean()), 1e-300))


def height_bands(ho_m, levels_m, wheel_radius_m) -> dict:
    """The points between each pair of fitted heights: ``{name: mask}``, the name in % of
    the wheel radius (:func:`~surrogate.checks.height_band`'s bands: the lowest closed,
    the others open below)."""
    band = height_band(ho_m, levels_m)
    out = {}
    for i, (a, b) in enumerate(zip(levels_m[:-1], levels_m[1:], strict=True)):
        name = f"{100 * a / wheel_radius_m:.0f}-{100 * b / wheel_radius_m:.0f} % wr"
        out[name] = band == i
    return out


def error_by_band(df, compared, pred, levels_m, wheel_radius_m) -> dict:
    """Relative prediction error of each metric between each pair of fitted heights
    (``compared[m]``: the points where metric ``m`` is compared; ``n``: the points of the
    band that were simulated)."""
    t_ok = (df["status"] == "ok").to_numpy()
    out = {}
    for name, band in height_bands(df["ho_m"], levels_m, wheel_radius_m).items():
        out[name] = {"n": int((band & t_ok).sum()), **{
            m: _relative_error(df.loc[band & compared[m], m].to_numpy(float),
                               np.asarray(p, float)[band & compared[m]])
            for m, p in pred.items()}}
    return out


def prediction_errors(df, pred, seed: int) -> tuple[dict, dict]:
    """Error of each prediction in ``pred`` against the simulated ``df`` (columns added to it).

    Returns
    -------
    errors : dict
        Per metric: mean error with its 95 % interval, mean absolute error and its
        ratio to the mean absolute simulated value (with its interval), points ``n``.
    compared : dict
        Per metric: the points where it is compared (simulations that ran; the
        landing pitch's where the vehicle landed on its wheels).
    """
    perr, compared = {}, {}
    t_ok = (df["status"] == "ok").to_numpy()
    for m, p in pred.items():
        df[f"{m}_predicted"] = p
        df[f"error_{m}"] = df[m] - p
        # the landing-pitch surfaces are fitted on landings on the wheels (a tip-over is
        # the tip-over classifier's): they are compared where the vehicle landed so
        sel = t_ok.copy()
        if m == LANDING and "lands_on_wheels" in df:
            sel &= df["lands_on_wheels"].to_numpy(bool)
        compared[m] = sel
        e = df.loc[sel, f"error_{m}"].to_numpy(float)
        ref = df.loc[sel, m].abs().to_numpy(float)
        keep = np.isfinite(e) & np.isfinite(ref)
        e, ref = e[keep], ref[keep]
        if not e.size:
            perr[m] = {k: math.nan for k in ("mean", "lo", "hi", "mean_abs", "rel_mean_abs",
                                             "rel_mean_abs_lo", "rel_mean_abs_hi")}
            perr[m]["n"] = 0
            continue
        lo, hi = bootstrap_mean_interval(e, seed=seed)
        alo, ahi = bootstrap_mean_interval(np.abs(e), seed=seed)
        den = max(float(ref.mean()), 1e-300)
        perr[m] = {"mean": float(e.mean()), "lo": lo, "hi": hi,
                   "mean_abs": float(np.abs(e).mean()),
                   "rel_mean_abs": float(np.abs(e).mean() / den),
                   "rel_mean_abs_lo": alo / den, "rel_mean_abs_hi": ahi / den, "n": int(e.size)}
    return perr, compared
