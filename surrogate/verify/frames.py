"""Per-point comparison of the table's closed loop with the baseline's, and its statistics."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from surrogate.verify.intervals import bootstrap_mean_interval, wilson_interval
from surrogate.verify.scoring import objectives

__all__ = ["METRICS", "LANDING", "BALLISTIC", "EXTRA_METRICS", "LANDING_COLUMNS", "ARM_SUFFIXES",
           "TIE_TOLERANCE", "IMPROVEMENTS", "level_frame", "fraction", "mean_ci"]

METRICS = ("delta_ec_j", "pitch_rate_t2_rad_s", "cdwo_s", "dxw_max_m")
LANDING = "landing_pitch_deg"
#: The ballistic phase's own pitch rate (the flight's where the vehicle flies, else t2's).
BALLISTIC = "pitch_rate_ballistic_rad_s"
EXTRA_METRICS = (LANDING, "max_abs_pitch_deg", "airborne_s", "speed_loss_m_s")
#: The flight's columns of a table with a flight law, for every arm (NaN where the rows
#: lack them): the rotation kept through the flight, the chassis' mean pitch rate over it,
#: the ballistic pitch rate, the peak vertical acceleration within 50 ms of the landing
#: and the time the law acted.
LANDING_COLUMNS = ("pitch_rate_flight_rad_s", "pitch_rate_flight_mean_rad_s",
                   "pitch_rate_ballistic_rad_s", "touchdown_accel_peak_m_s2", "flight_active_s")
#: Column suffix of each arm: the table (its decisions and its law), the baseline, the
#: law (the baseline's decisions and the table's law).
ARM_SUFFIXES = {"table": "", "baseline": "_baseline", "law": "_law"}
_FLAGS = ("crossed", "dxw_exceeds_limit", "tipped_over")
#: Scores closer than this (in units of the cell's normalised objective range) are a tie:
#: 0.1 % of the range, ten times below the simulator's own accuracy (1 % RMS against a
#: ten times finer step). A table whose decision is the baseline's, looked up in float32
#: by the exported C (6.4f is 6.4000001), differs from the baseline by about 1e-8.
TIE_TOLERANCE = 1e-3
# improvement: positive is better than the baseline
IMPROVEMENTS = {
    "delta_ec_j": lambda t, b: b - t,
    "abs_pitch_rate_t2_rad_s": lambda t, b: np.abs(b) - np.abs(t),
    "cdwo_s": lambda t, b: t - b,
    "dxw_max_m": lambda t, b: b - t,
}
_IMPROVEMENT_SOURCE = {"abs_pitch_rate_t2_rad_s": "pitch_rate_t2_rad_s"}


def fraction(flags, n=None) -> dict:
    """The fraction of true ``flags`` with its Wilson 95 % interval."""
    flags = np.asarray(flags, bool)
    n = flags.size if n is None else n
    k = int(flags.sum())
    lo, hi = wilson_interval(k, n)
    return {"fraction": k / n if n else math.nan, "lo": lo, "hi": hi, "n": int(n)}


def mean_ci(x, seed) -> dict:
    """Mean of the finite ``x`` with its bootstrap 95 % interval, median, fraction > 0."""
    x = np.asarray(x, float)
    x = x[np.isfinite(x)]
    lo, hi = bootstrap_mean_interval(x, seed=seed)
    return {"mean": float(x.mean()) if x.size else math.nan, "lo": lo, "hi": hi,
            "median": float(np.median(x)) if x.size else math.nan,
            "fraction_improved": float((x > 0).mean()) if x.size else math.nan,
            "n": int(x.size)}



def _row_value(row, key):
    try:
        return float(row.get(key, math.nan))
    except (TypeError, ValueError):
        return math.nan


def _flag(row, key):
    v = row.get(key)
    if isinstance(v, str):
        return v.strip().lower() in ("true", "1")
    return bool(v) if v is not None and not (isinstance(v, float) and math.isnan(v)) else False


def _arm_columns(row: dict, r: dict, suffix: str) -> None:
    """The flight columns of one arm's dataset row ``r`` into ``row``."""
    row[f"status{suffix}"] = r.get("status")
    row[f"lands_on_wheels{suffix}"] = _flag(r, "lands_on_wheels")
    for f in _FLAGS:
        row[f"{f}{suffix}"] = _flag(r, f)
    for m in METRICS + EXTRA_METRICS + LANDING_COLUMNS:
        row[f"{m}{suffix}"] = _row_value(r, m)


def level_frame(vc, ho, t_rows, b_rows, scorer, law_rows=None,
                landing: bool = False) -> pd.DataFrame:
    """Per-point table: closed loop (``t_rows``) against the baseline (``b_rows``), scored.

    With ``landing`` (a table with a flight law) every arm gets the flight's columns
    (:data:`LANDING_COLUMNS`, ``lands_on_wheels``); ``law_rows``, the law arm's rows,
    add the law arm's columns (suffix ``_law``).
    """
    rows = []
    for k in range(len(vc)):
        t, b = t_rows[k], b_rows[k]
        tau = _row_value(t, "tau_nm")
        row = {"vc_m_s": vc[k], "ho_m": ho[k], "cav_ns_mm": _row_value(t, "cav_ns_mm"),
               "tau_nm": tau, "torque_policy": "constant" if math.isfinite(tau) else "hold-speed",
               "cav_baseline_ns_mm": _row_value(b, "cav_ns_mm"),
               "status": t.get("status"), "status_baseline": b.get("status")}
        for f in ("crossed", "dxw_exceeds_limit", "tipped_over"):
            row[f] = _flag(t, f)
            row[f"{f}_baseline"] = _flag(b, f)
        if "lands_on_wheels" in t:
            row["lands_on_wheels"] = _flag(t, "lands_on_wheels")
        for m in METRICS + EXTRA_METRICS:
            row[m] = _row_value(t, m)
            row[f"{m}_baseline"] = _row_value(b, m)
        if landing:
            row["lands_on_wheels"] = _flag(t, "lands_on_wheels")
            row["lands_on_wheels_baseline"] = _flag(b, "lands_on_wheels")
            for m in LANDING_COLUMNS:
                row[m] = _row_value(t, m)
                row[f"{m}_baseline"] = _row_value(b, m)
        pitch = getattr(scorer, "pitch", "pitch_rate_t2_rad_s")
        if pitch not in row:
            row[pitch], row[f"{pitch}_baseline"] = _row_value(t, pitch), _row_value(b, pitch)
        if law_rows is not None:
            _arm_columns(row, law_rows[k], ARM_SUFFIXES["law"])
        rows.append(row)
    df = pd.DataFrame(rows)
    for k, fn in IMPROVEMENTS.items():
        src = _IMPROVEMENT_SOURCE.get(k, k)
        df[f"improvement_{k}"] = fn(df[src].to_numpy(float), df[f"{src}_baseline"].to_numpy(float))
    pitch = getattr(scorer, "pitch", "pitch_rate_t2_rad_s")
    st = scorer.score(df["vc_m_s"], df["ho_m"], objectives(df["delta_ec_j"],
                      df[pitch], df["cdwo_s"]))
    sb = scorer.score(df["vc_m_s"], df["ho_m"], objectives(df["delta_ec_j_baseline"],
                      df[f"{pitch}_baseline"], df["cdwo_s_baseline"]))
    df["score"], df["score_baseline"] = st, sb
    t_ok, b_ok = (df["status"] == "ok").to_numpy(), (df["status_baseline"] == "ok").to_numpy()
    tol = TIE_TOLERANCE
    with np.errstate(invalid="ignore"):
        better_or_equal = np.isfinite(st) & (~np.isfinite(sb) | (st <= sb + tol))
    # a failed closed-loop run is worse, unless the baseline failed too
    df["no_worse"] = np.where(t_ok, better_or_equal | ~b_ok, ~b_ok)
    df["improvement_score"] = np.where(t_ok & b_ok, sb - st, np.nan)
    return df
