"""The verdict that leads ``report.html``: the gate's result, where the table acts, what it
gains there and over all, tip-over and landing, where it falls back and why.

:func:`verdict` returns the numbers as a dict of words and rows for the page's
template; nothing here writes HTML.
"""

from __future__ import annotations

import math
from collections import Counter

import numpy as np

from surrogate.report._labels import human_value

#: Improvements shown in the verdict: column, label, scale to the unit shown.
GAINS = (("improvement_delta_ec_j", "ΔEc saved (J)", 1.0),
         ("improvement_abs_pitch_rate_t2_rad_s", "|pitch rate at t2| reduced (rad/s)", 1.0),
         ("improvement_cdwo_s", "CDWO lengthened (ms)", 1e3),
         ("improvement_dxw_max_m", "Δx_w max reduced (mm)", 1e3),
         ("improvement_score", "scalarised objective improved (1)", 1.0))


def pct(fraction, lo, hi) -> str:
    """A fraction and its interval in per cent: ``97.5 % [90.1, 99.3]``."""
    if not (isinstance(fraction, (int, float)) and math.isfinite(fraction)):
        return "—"
    return f"{100 * fraction:.1f} % [{100 * lo:.1f}, {100 * hi:.1f}]"


def _share(k: int, n: int) -> str:
    return f"{k} of {n} ({100 * k / n:.1f} %)" if n else "none"


def _bools(s) -> np.ndarray:
    return s.astype(str).str.lower().isin(("true", "1", "1.0")).to_numpy()


def _rate(flags) -> str:
    from surrogate.verify.intervals import wilson_interval

    k, n = int(np.sum(flags)), int(np.size(flags))
    if n == 0:
        return "—"
    lo, hi = wilson_interval(k, n)
    return pct(k / n, lo, hi) + f" (n {n})"


def _mean(x, scale: float) -> str:
    from surrogate.verify.intervals import bootstrap_mean_interval

    a = np.asarray(x, float) * scale
    a = a[np.isfinite(a)]
    if a.size == 0:
        return "—"
    lo, hi = bootstrap_mean_interval(a, seed=0)
    return f"{a.mean():.3g} [{lo:.3g}, {hi:.3g}] (n {a.size})"


def acting(points, cav_max: float) -> np.ndarray:
    """Points whose decision is not the baseline's (a lower c_AV or a constant torque)."""
    cav = points["cav_ns_mm"].to_numpy(float)
    base = (points["cav_baseline_ns_mm"].to_numpy(float)
            if "cav_baseline_ns_mm" in points else np.full(len(points), cav_max))
    const = points["torque_policy"].astype(str).to_numpy() == "constant" \
        if "torque_policy" in points else np.zeros(len(points), bool)
    return (np.abs(cav - base) > 1e-6) | const


def _cells_acting(frame, cav_max: float) -> np.ndarray:
    feas = _bools(frame["feasible"])
    pol = (frame["torque_policy"].astype(str).to_numpy() == "constant"
           if "torque_policy" in frame else np.ones(len(frame), bool))
    return feas & ((np.abs(frame["cav_ns_mm"].to_numpy(float) - cav_max) > 1e-6) | pol)


def _gate(summary: dict) -> dict:
    from surrogate.verify.landing import NO_WORSE_LO_MIN, NO_WORSE_MIN

    landing = summary.get("landing")
    if landing is not None:
        return {"pass": bool(landing["pass"]), "lines": landing["checks"],
                "rule": f"every landing check of the table with its flight law "
                        f"({landing['flight_law']})"}
    nw = summary["no_worse"]
    ok = nw["fraction"] >= NO_WORSE_MIN and nw["lo"] >= NO_WORSE_LO_MIN
    return {"pass": bool(ok), "rule": "no worse than the baseline at enough points",
            "lines": [{"check": "no worse than the baseline on the scalarised objective",
                       "pass": bool(ok), "measured": pct(nw["fraction"], nw["lo"], nw["hi"])
                       + f" of {nw['n']} points",
                       "required": f">= {100 * NO_WORSE_MIN:g} % (lower bound >= "
                                   f"{100 * NO_WORSE_LO_MIN:g} %)"}]}


def fallback_counts(frame) -> dict:
    """Fallback cells of ``table.csv`` by reason, chosen cells by binding constraint."""
    feas = _bools(frame["feasible"])
    reasons = Counter()
    for text in frame.loc[~feas, "reason"].fillna("").astype(str):
        for part in text.split(";"):
            if ":" in part:
                reasons[part.split(":")[0].strip()] += 1
    binding = Counter()
    for text in frame.loc[feas, "binding"].fillna("none").astype(str):
        for part in text.split(";"):
            binding[part.strip() or "none"] += 1
    n_ok = int(feas.sum())
    return {"n": int((~feas).sum()), "of": len(frame),
            "reasons": [[human_value(k), str(v)] for k, v in reasons.most_common()],
            "binding": [[human_value(k), str(v), f"{100 * v / n_ok:.1f} %"]
                        for k, v in binding.most_common()] if n_ok else []}


def _safety(summary: dict, points) -> list[list[str]]:
    rates = summary.get("rates", {})
    rows = []
    for key, words in (("tipped_over", "tip-over rate"), ("crossed", "crossing rate"),
                       ("travel_overrun", "travel-overrun rate")):
        if key in rates:
            t, b = rates[key]["table"], rates[key]["baseline"]
            rows.append([words, pct(t["fraction"], t["lo"], t["hi"]),
                         pct(b["fraction"], b["lo"], b["hi"])])
    if points is not None and "lands_on_wheels" in points:
        rows.append(["landings on wheels", _rate(_bools(points["lands_on_wheels"])), "—"])
    landing = summary.get("landing")
    if landing is not None:
        t, b = landing["arms"]["table"], landing["arms"]["baseline"]
        for key, words in (("abs_landing_pitch_median_deg",
                            "median |landing pitch| on wheels (deg)"),):
            rows.append([words, *(f"{d[key]['value']:.3g} [{d[key]['lo']:.3g}, "
                                  f"{d[key]['hi']:.3g}]" if math.isfinite(d[key]["value"])
                                  else "—" for d in (t, b))])
    return rows


def verdict(summary: dict, points, frame, cav_max: float) -> dict:
    """The verdict's words and rows.

    Parameters
    ----------
    summary : dict
        ``verify.summary.json``.
    points : pandas.DataFrame or None
        ``verify.csv``.
    frame : pandas.DataFrame or None
        ``table.csv``.
    cav_max : float
        The baseline's damping (Ns/mm).

    Returns
    -------
    dict
        ``gate`` (``pass``, ``rule``, ``lines``), ``lead`` (sentences), ``gains``
        (rows: quantity, where the table acts, over all points), ``safety`` (rows:
        quantity, table, baseline) and ``fallback`` (counts, reasons, binding
        constraints).
    """
    out = {"gate": _gate(summary), "lead": [], "gains": [], "safety": _safety(summary, points),
           "fallback": fallback_counts(frame) if frame is not None else None}
    if frame is not None:
        k = int(_cells_acting(frame, cav_max).sum())
        out["lead"].append(f"The table acts (a decision other than the baseline's: c_AV = "
                           f"{cav_max:g} Ns/mm, hold speed) in {_share(k, len(frame))} cells "
                           "of the envelope.")
    if points is not None and len(points):
        act = acting(points, cav_max)
        nw = _bools(points["no_worse"])
        out["lead"].append(f"It acts at {_share(int(act.sum()), len(points))} verification "
                           f"points; where it acts it is no worse than the baseline at "
                           f"{_rate(nw[act])}, over all points at {_rate(nw)}.")
        out["gains"] = [[words, _mean(points.loc[act, col], s), _mean(points[col], s)]
                        for col, words, s in GAINS if col in points]
    return out
