"""Validation of fitted surfaces on held-out trials.

For every fitted metric the held-out trials of status ``"ok"`` whose
``ho_m`` lies inside the fitted range are predicted (between DoE heights by
the between-heights scheme) and compared with the observations:

* ``rmse`` -- ``sqrt(mean(e^2))``;
* ``nrmse`` -- ``rmse / (max(y) - min(y))``, the range of the metric over
  all held-out observations (range-normalised, comparable across metrics
  and across bands);
* ``mae``, ``bias`` (mean of prediction minus observation);
* ``coverage95`` -- share of observations inside the 95 % prediction
  bounds of ``interval_kind`` (near 0.95 when the interval is right), with
  its Wilson 95 % interval ``coverage95_lo``, ``coverage95_hi``, the mean
  width of the bounds ``width95_mean`` and ``in_range``: the coverage lies
  in [0.90, 0.99] (empty below 20 trials, too few to tell). The kind is
  resolved by ``surrogate.surfaces.interval_kind.resolve_interval_kind``
  (``"auto"``: the conformal interval where the fits hold it, else the
  observation interval), as the optimiser's robust rules resolve it.

One row per metric over all heights (``ho_low_m`` and ``ho_high_m`` NaN),
then one per band of heights: the trials at a fitted height form the band
``[h, h]``, those between two fitted heights ``h_a < hO < h_b`` the band
``[h_a, h_b]`` (a held-out Latin hypercube has no repeated heights). Trials
outside the fitted ``hO`` range and failed trials are excluded and counted.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from surrogate.checks import COVERAGE_MIN_POINTS as _MIN_TRIALS
from surrogate.checks import COVERAGE_RANGE as _COVERAGE_RANGE
from surrogate.errors import InputError
from surrogate.surfaces.between import bracket
from surrogate.surfaces.dataset import (
    OPTIONAL_METRICS,
    TAU_DATA_COLUMN,
    base_metric,
    is_tau_metric,
    lands_on_wheels,
)
from surrogate.surfaces.interval_kind import resolve_interval_kind

__all__ = ["frame_predictions", "validate_heldout", "VALIDATION_COLUMNS"]

VALIDATION_COLUMNS = (
    "metric", "ho_low_m", "ho_high_m", "n", "rmse", "nrmse", "mae", "bias", "coverage95",
    "coverage95_lo", "coverage95_hi", "width95_mean", "in_range", "interval_kind",
)


def _data_columns(metric: str):
    if is_tau_metric(metric):
        return ["vc_m_s", "cav_ns_mm", TAU_DATA_COLUMN], base_metric(metric)
    return ["vc_m_s", "cav_ns_mm"], metric


def frame_predictions(fitset, df: pd.DataFrame, metric: str, kind: str = "auto"):
    """Predictions of ``metric`` for the trials of ``df`` it applies to.

    Rows used: status ``"ok"`` (if the column exists), ``ho_m`` inside the
    fitted range and, for the two-variable models of a data set with a
    torque factor, hold-speed trials when there are any.

    ``kind`` is the interval's (see ``resolve_interval_kind``).

    Returns
    -------
    pandas.DataFrame
        Columns ``ho_m, y, yhat, low, high`` (95 % bounds of ``kind``) and
        ``exceeds`` (``dxw_exceeds_limit`` when present), indexed like ``df``.
    """
    cols, target = _data_columns(metric)
    kind = resolve_interval_kind(fitset, kind, option="the validation's interval kind")
    for col in ["ho_m", *cols, target]:
        if col not in df.columns:
            raise InputError(
                f"held-out data has no column {col!r}, needed to validate {metric}"
            )
    rows = df
    if "status" in df.columns:
        rows = rows[rows["status"].astype(str) == "ok"]
    lo, hi = fitset.ho_levels_m[0], fitset.ho_levels_m[-1]
    ho = pd.to_numeric(rows["ho_m"], errors="coerce")
    rows = rows[(ho >= lo - 1e-9) & (ho <= hi + 1e-9)]
    if is_tau_metric(metric):
        # every trial at its mean torque; a decision model's constant-torque twin is the
        # constant-torque policy's surface: only those trials
        if getattr(fitset, "decision", None) is not None and "torque_policy" in rows.columns:
            rows = rows[rows["torque_policy"].astype(str) == "constant"]
    elif fitset.has_torque_factor and "torque_policy" in rows.columns:
        hold = rows[rows["torque_policy"].astype(str) == "hold-speed"]
        rows = hold if len(hold) else rows
    if base_metric(metric) in OPTIONAL_METRICS:  # trials without the value (no landing)
        rows = rows[np.isfinite(pd.to_numeric(rows[target], errors="coerce"))]
    if base_metric(metric) == "landing_pitch_deg" and "lands_on_wheels" in rows.columns:
        rows = rows[lands_on_wheels(rows)]  # nor those that tipped over (as in the fit)
    out = pd.DataFrame(index=rows.index, columns=["ho_m", "y", "yhat", "low", "high"],
                       dtype=float)
    out["ho_m"] = rows["ho_m"].astype(float)
    out["y"] = pd.to_numeric(rows[target], errors="coerce")
    for h, group in rows.groupby(rows["ho_m"].astype(float)):
        X = group[cols].to_numpy(dtype=float)
        out.loc[group.index, "yhat"] = fitset.predict(metric, h, X)
        low, high = fitset.predict_interval(metric, h, X, level=0.95, kind=kind)
        out.loc[group.index, "low"] = low
        out.loc[group.index, "high"] = high
    if "dxw_exceeds_limit" in rows.columns:
        out["exceeds"] = rows["dxw_exceeds_limit"].astype(str).str.lower().isin(["true", "1"])
    else:
        out["exceeds"] = False
    return out


def _coverage(part) -> dict:
    """The coverage of the bounds over the trials of ``part`` and its Wilson 95 % interval."""
    inside = (part.y >= part.low) & (part.y <= part.high)
    n, k = int(len(part)), int(inside.sum())
    lo = hi = float("nan")
    if n:
        from scipy.stats import binomtest

        ci = binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
        lo, hi = float(ci.low), float(ci.high)
    cov = k / n if n else float("nan")
    return {"coverage95": cov, "coverage95_lo": lo, "coverage95_hi": hi,
            "width95_mean": float(np.mean(part.high - part.low)) if n else float("nan"),
            "in_range": (bool(_COVERAGE_RANGE[0] <= cov <= _COVERAGE_RANGE[1])
                         if n >= _MIN_TRIALS else None)}


def _scores(metric, band, part, span=None, kind="observation"):
    e = part.yhat - part.y
    y = part.y
    rmse = float(np.sqrt(np.mean(e**2)))
    if span is None:
        span = float(y.max() - y.min())
    return {
        "metric": metric,
        "ho_low_m": band[0],
        "ho_high_m": band[1],
        "n": int(len(part)),
        "rmse": rmse,
        "nrmse": rmse / span if span > 0 else float("nan"),
        "mae": float(np.mean(np.abs(e))),
        "bias": float(np.mean(e)),
        **_coverage(part),
        "interval_kind": kind,
    }


def validate_heldout(fitset, df: pd.DataFrame, kind: str = "auto"):
    """RMSE, normalised RMSE and interval coverage of every metric on held-out trials.

    ``kind`` is the interval's: ``"auto"`` (the conformal interval where the
    fits hold it, else the observation interval), ``"observation"`` or
    ``"conformal"``.

    Returns
    -------
    table : pandas.DataFrame
        Columns :data:`VALIDATION_COLUMNS`; the band is NaN on the row over
        all heights.
    counts : dict
        ``n_rows``, ``n_failed`` (status other than ok) and ``n_outside``
        (``hO`` outside the fitted range).
    """
    if "ho_m" not in df.columns:
        raise InputError("held-out data has no column 'ho_m'; give a dataset CSV")
    kind = resolve_interval_kind(fitset, kind, option="the validation's interval kind")
    rows = []
    for metric in fitset.metrics:
        pred = frame_predictions(fitset, df, metric, kind)
        bad = pred.y.isna()
        if bad.any():
            raise InputError(
                f"held-out column {_data_columns(metric)[1]} has {int(bad.sum())} NaN "
                f"value(s) in trials of status 'ok' (rows "
                f"{', '.join(str(i) for i in pred.index[bad][:5])}); fix the data"
            )
        if pred.empty:
            continue
        span = float(pred.y.max() - pred.y.min())
        rows.append(_scores(metric, (float("nan"), float("nan")), pred, span, kind))
        levels = fitset.ho_levels_m
        bands = [bracket(levels, h)[:2] for h in pred.ho_m]
        pred = pred.assign(lo=[levels[a] for a, _ in bands], hi=[levels[b] for _, b in bands])
        for (lo, hi), part in pred.groupby(["lo", "hi"]):
            rows.append(_scores(metric, (float(lo), float(hi)), part, span, kind))
    if not rows:
        raise InputError(
            f"held-out data has no trial of status 'ok' inside the fitted heights "
            f"[{fitset.ho_levels_m[0]:g}, {fitset.ho_levels_m[-1]:g}] m; nothing to validate"
        )
    status = df["status"].astype(str) if "status" in df.columns else pd.Series("ok", df.index)
    ho = pd.to_numeric(df["ho_m"], errors="coerce")
    inside = (ho >= fitset.ho_levels_m[0] - 1e-9) & (ho <= fitset.ho_levels_m[-1] + 1e-9)
    counts = {
        "n_rows": int(len(df)),
        "n_failed": int((status != "ok").sum()),
        "n_outside": int(((status == "ok") & ~inside).sum()),
    }
    return pd.DataFrame(rows, columns=list(VALIDATION_COLUMNS)), counts
