"""The landing verdict of a table with a flight law: per-arm rates and landings, the checks.

:func:`landing_summary` reads the per-point frame of
:func:`~surrogate.verify.frames.level_frame` (one column set per arm, see
:data:`~surrogate.verify.frames.ARM_SUFFIXES`) and gives, per arm, with 95 %
intervals (Wilson for rates, bootstrap for means and medians): the tip-over,
crossing, travel-overrun and landing-on-wheels rates, the median and mean
``|landing pitch|`` over the landings on wheels, the median peak vertical
acceleration at touchdown (m/s² and g) and the flight time. :func:`landing_checks`
states the required results as pass/fail lines:

- the table's tip-over rate at most half the baseline's, and its upper 95 % bound
  below the baseline's point estimate;
- at most :data:`FALLBACK_MAX` of the table's cells at the fallback;
- the table's median ``|landing pitch|`` over its landings on wheels at most
  :data:`LANDING_PITCH_MAX_DEG`;
- no worse than the baseline on the scalarised objective at
  :data:`NO_WORSE_MIN` of the points, the lower bound at least :data:`NO_WORSE_LO_MIN`;
- a crossing rate at least the baseline's; travel overruns no more frequent.

:func:`tipover_map` bins the tip-overs of one arm over vc × hO.
"""

from __future__ import annotations

import math

import numpy as np

from surrogate.crossing_table import FALLBACK_SCORE
from surrogate.verify.frames import ARM_SUFFIXES, LANDING, fraction
from surrogate.verify.intervals import bootstrap_mean_interval, bootstrap_median_interval

__all__ = ["landing_summary", "landing_checks", "fallback_fraction", "tipover_map",
           "landing_lines", "stat_ci", "STANDARD_GRAVITY_M_S2", "FALLBACK_MAX",
           "LANDING_PITCH_MAX_DEG", "NO_WORSE_MIN", "NO_WORSE_LO_MIN"]

#: Standard gravity (m/s²): the touchdown acceleration in g.
STANDARD_GRAVITY_M_S2 = 9.80665
#: Largest fraction of the table's cells at the fallback.
FALLBACK_MAX = 0.25
#: Largest median ``|landing pitch|`` over the landings on wheels (deg).
LANDING_PITCH_MAX_DEG = 10.0
#: Smallest fraction of points no worse than the baseline, and its lower bound.
NO_WORSE_MIN, NO_WORSE_LO_MIN = 0.90, 0.85
_RATES = (("tipped_over", "tipped_over"), ("crossed", "crossed"),
          ("travel_overrun", "dxw_exceeds_limit"), ("lands_on_wheels", "lands_on_wheels"))


def fallback_fraction(table) -> dict:
    """The cells where the table falls back: not feasible, or scored as the fallback.

    Returns
    -------
    dict
        ``fraction``, ``n_fallback`` and ``n_cells``.
    """
    f = table.frame
    fb = np.zeros(len(f), bool)
    if "feasible" in f:
        fb |= ~f["feasible"].to_numpy(bool)
    if "score" in f:
        fb |= f["score"].to_numpy(float) == FALLBACK_SCORE
    n = int(len(f))
    return {"fraction": float(fb.mean()) if n else math.nan, "n_fallback": int(fb.sum()),
            "n_cells": n}


def _column(df, name):
    """A column of ``df`` as floats, NaN when the frame lacks it."""
    if name in df:
        return df[name].to_numpy(float)
    return np.full(len(df), math.nan)


def _flags(df, name):
    return df[name].to_numpy(bool) if name in df else np.zeros(len(df), bool)


def stat_ci(x, seed, median: bool) -> dict:
    """Median or mean of the finite ``x`` with its bootstrap 95 % interval, and ``n``."""
    x = np.asarray(x, float)
    x = x[np.isfinite(x)]
    if median:
        lo, hi = bootstrap_median_interval(x, seed=seed)
        v = float(np.median(x)) if x.size else math.nan
    else:
        lo, hi = bootstrap_mean_interval(x, seed=seed)
        v = float(x.mean()) if x.size else math.nan
    return {"value": v, "lo": lo, "hi": hi, "n": int(x.size)}


def _arm(df, suffix: str, seed: int) -> dict:
    """The rates and landings of the arm whose columns end in ``suffix``."""
    ran = df[f"status{suffix}"].notna().to_numpy() if f"status{suffix}" in df else None
    out = {name: fraction(_flags(df, f"{col}{suffix}")) for name, col in _RATES}
    on = _flags(df, f"lands_on_wheels{suffix}")
    pitch = np.abs(_column(df, f"{LANDING}{suffix}"))[on]
    out["abs_landing_pitch_median_deg"] = stat_ci(pitch, seed, True)
    out["abs_landing_pitch_mean_deg"] = stat_ci(pitch, seed, False)
    acc = _column(df, f"touchdown_accel_peak_m_s2{suffix}")
    med = stat_ci(acc, seed, True)
    out["touchdown_accel_peak_median_m_s2"] = med
    out["touchdown_accel_peak_median_g"] = {
        k: (v / STANDARD_GRAVITY_M_S2 if k != "n" else v) for k, v in med.items()}
    air = _column(df, f"airborne_s{suffix}")
    out["flight_mean_s"] = stat_ci(air[air > 0.0], seed, False)
    out["flew"] = fraction(np.isfinite(air) & (air > 0.0))
    out["flight_law_active_mean_s"] = stat_ci(_column(df, f"flight_active_s{suffix}"), seed,
                                              False)
    out["n"] = int(len(df) if ran is None else ran.sum())
    return out


def landing_summary(df, table, seed: int, arms=("table", "baseline", "law")) -> dict:
    """Per-arm landing statistics, the fallback fraction and the checks.

    Parameters
    ----------
    df : DataFrame
        Per-point frame with the columns of every arm in ``arms``.
    table : CrossingTable
        The verified table (its fallback cells).
    seed : int
        Seed of the bootstrap.
    arms : sequence of str
        Arms present in ``df`` (keys of :data:`~surrogate.verify.frames.ARM_SUFFIXES`).

    Returns
    -------
    dict
        ``arms`` (per arm: each rate as ``fraction``, ``lo``, ``hi``, ``n``; each
        statistic as ``value``, ``lo``, ``hi``, ``n``), ``fallback`` and ``checks``
        (filled by :func:`landing_checks` from the no-worse fraction).
    """
    return {"arms": {a: _arm(df, ARM_SUFFIXES[a], seed) for a in arms},
            "fallback": fallback_fraction(table)}


def _line(name, passed, measured, required) -> dict:
    return {"check": name, "pass": bool(passed), "measured": measured, "required": required}


def _pct(d) -> str:
    return f"{100 * d['fraction']:.1f} % [{100 * d['lo']:.1f}, {100 * d['hi']:.1f}]"


def landing_checks(landing: dict, no_worse: dict) -> list[dict]:
    """The required results as pass/fail lines (``check``, ``pass``, ``measured``,
    ``required``); a quantity that could not be measured fails."""
    t, b = landing["arms"]["table"], landing["arms"]["baseline"]
    tt, bt = t["tipped_over"], b["tipped_over"]
    with np.errstate(invalid="ignore"):
        tip_ok = tt["fraction"] <= 0.5 * bt["fraction"] and tt["hi"] < bt["fraction"]
    fb = landing["fallback"]
    pitch = t["abs_landing_pitch_median_deg"]
    nw_ok = no_worse["fraction"] >= NO_WORSE_MIN and no_worse["lo"] >= NO_WORSE_LO_MIN
    tc, bc = t["crossed"], b["crossed"]
    to, bo = t["travel_overrun"], b["travel_overrun"]
    return [
        _line("tip-over rate at most half the baseline's", tip_ok,
              f"table {_pct(tt)}, baseline {_pct(bt)}",
              "table <= 0.5 x baseline and the table's upper bound < the baseline's rate"),
        _line("fallback cells", fb["fraction"] <= FALLBACK_MAX,
              f"{fb['n_fallback']} of {fb['n_cells']} cells ({100 * fb['fraction']:.1f} %)",
              f"<= {100 * FALLBACK_MAX:g} %"),
        _line("median |landing pitch| over the landings on wheels",
              pitch["value"] <= LANDING_PITCH_MAX_DEG,
              f"{pitch['value']:.2f} deg [{pitch['lo']:.2f}, {pitch['hi']:.2f}], "
              f"{pitch['n']} landings", f"<= {LANDING_PITCH_MAX_DEG:g} deg"),
        _line("no worse than the baseline on the scalarised objective", nw_ok,
              _pct(no_worse), f">= {100 * NO_WORSE_MIN:g} % (lower bound >= "
              f"{100 * NO_WORSE_LO_MIN:g} %)"),
        _line("crossing rate at least the baseline's", tc["fraction"] >= bc["fraction"],
              f"table {_pct(tc)}, baseline {_pct(bc)}", "table >= baseline"),
        _line("travel overruns no more frequent than the baseline's",
              to["fraction"] <= bo["fraction"], f"table {_pct(to)}, baseline {_pct(bo)}",
              "table <= baseline"),
    ]


def tipover_map(df, suffix: str = "", bins: int = 4, vc_edges=None, ho_edges=None) -> dict:
    """The tip-over rate of one arm over ``bins`` x ``bins`` equal vc × hO bins.

    Returns
    -------
    dict
        ``vc_edges_m_s``, ``ho_edges_m`` (``bins + 1`` each, over the points' range
        unless given), ``rate`` and ``n`` (arrays (vc bins, hO bins); rate NaN in an
        empty bin).

    Examples
    --------
    >>> import pandas as pd
    >>> df = pd.DataFrame({"vc_m_s": [1.0, 2.0, 9.0, 10.0], "ho_m": [0.01, 0.02, 0.05, 0.06],
    ...                    "tipped_over": [False, False, True, False]})
    >>> m = tipover_map(df, bins=2)
    >>> m["n"].tolist(), float(m["rate"][1, 1])
    ([[2, 0], [0, 2]], 0.5)
    """
    vc, ho = df["vc_m_s"].to_numpy(float), df["ho_m"].to_numpy(float)
    tip = _flags(df, f"tipped_over{suffix}")
    ve = (np.linspace(vc.min(), vc.max(), bins + 1) if vc_edges is None
          else np.asarray(vc_edges, float))
    he = (np.linspace(ho.min(), ho.max(), bins + 1) if ho_edges is None
          else np.asarray(ho_edges, float))
    i = np.clip(np.searchsorted(ve, vc, side="right") - 1, 0, ve.size - 2)
    j = np.clip(np.searchsorted(he, ho, side="right") - 1, 0, he.size - 2)
    n = np.zeros((ve.size - 1, he.size - 1), int)
    k = np.zeros_like(n)
    np.add.at(n, (i, j), 1)
    np.add.at(k, (i, j), tip.astype(int))
    with np.errstate(invalid="ignore", divide="ignore"):
        rate = np.where(n > 0, k / np.maximum(n, 1), np.nan)
    return {"vc_edges_m_s": ve, "ho_edges_m": he, "rate": rate, "n": n}


def _fmt_stat(d, unit: str, scale: float = 1.0) -> str:
    if not math.isfinite(d["value"]):
        return f"— (n {d['n']})"
    return (f"{scale * d['value']:.3g} {unit} [{scale * d['lo']:.3g}, {scale * d['hi']:.3g}] "
            f"(n {d['n']})")


def landing_lines(landing: dict) -> list[str]:
    """The landing verdict as text lines: the checks, then each arm."""
    checks = landing.get("checks", [])
    verdict = "pass" if checks and all(c["pass"] for c in checks) else "FAIL"
    lines = [f"  landing verdict: {verdict}"]
    for c in checks:
        lines.append(f"    [{'pass' if c['pass'] else 'FAIL'}] {c['check']}: {c['measured']} "
                     f"(required {c['required']})")
    for arm, d in landing["arms"].items():
        lines.append(
            f"  {arm:8s} tip-over {_pct(d['tipped_over'])}, crossed {_pct(d['crossed'])}, "
            f"overrun {_pct(d['travel_overrun'])}, on wheels {_pct(d['lands_on_wheels'])}")
        lines.append(
            f"  {'':8s} |landing pitch| median "
            f"{_fmt_stat(d['abs_landing_pitch_median_deg'], 'deg')}, mean "
            f"{_fmt_stat(d['abs_landing_pitch_mean_deg'], 'deg')}; touchdown peak accel. "
            f"median {_fmt_stat(d['touchdown_accel_peak_median_m_s2'], 'm/s2')} = "
            f"{_fmt_stat(d['touchdown_accel_peak_median_g'], 'g')}; flight "
            f"{_fmt_stat(d['flight_mean_s'], 'ms', 1e3)}")
    for row in landing.get("sweep", []):
        t = row["tipped_over"]
        lines.append(f"  landing sweep {row['label']:38s} tip-over {_pct(t)} (n {t['n']})")
    for note in landing.get("sweep_notes", []):
        lines.append(f"  landing sweep: {note}")
    return lines
