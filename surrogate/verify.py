"""Closed-loop verification of a table in the simulator.

:func:`verify_table` draws seeded (vc, hO) points inside the table's range
and off the paper's DoE levels, looks up c_AV and τ with the exported
semantics (:func:`surrogate.export.lookup`), and simulates each point twice:
with the table's settings and with the paper's baseline (maximum damping,
hold-speed torque). It reports per point and in summary the simulated
metrics, the improvement over the baseline and the error of the surrogate's
prediction.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from surrogate.checks import check_seed, check_table
from surrogate.errors import InputError
from surrogate.export import lookup
from surrogate.export.writers import fallbacks

__all__ = ["VerifyReport", "verify_points", "verify_table", "DOE_VC_M_S", "DOE_HO_PCT_WR"]

log = logging.getLogger(__name__)

DOE_VC_M_S = (3.0, 6.0, 9.0, 12.0, 15.0)
DOE_HO_PCT_WR = (25.0, 50.0, 80.0, 90.0, 100.0)
METRICS = ("delta_ec_j", "pitch_rate_t2_rad_s", "cdwo_s", "dxw_max_m")


@dataclass
class VerifyReport:
    """Per-point results (``points``) and the summary (``summary``)."""

    points: pd.DataFrame
    summary: dict

    def text(self) -> str:
        s = self.summary
        lines = [f"{s['n_points']} points (seed {s['seed']}), {s['n_failed']} failed simulations"]
        for k in ("delta_ec_j", "abs_pitch_rate_t2_rad_s", "cdwo_s"):
            d = s["improvement"][k]
            lines.append(f"  {k:26s} improvement mean {d['mean']:+.4g}, median "
                         f"{d['median']:+.4g}, improved at {100 * d['fraction_improved']:.0f}%")
        lines.append(f"  crossed: table {100 * s['crossed_table']:.0f}%, baseline "
                     f"{100 * s['crossed_baseline']:.0f}%; travel limit exceeded: table "
                     f"{100 * s['dxw_exceeded_table']:.0f}%, baseline "
                     f"{100 * s['dxw_exceeded_baseline']:.0f}%")
        for k, d in s["prediction_error"].items():
            lines.append(f"  prediction error {k:22s} mean {d['mean']:+.4g}, mean abs "
                         f"{d['mean_abs']:.4g}, rel. mean abs {100 * d['rel_mean_abs']:.1f}%")
        return "\n".join(lines)


def verify_points(table, n: int, seed: int, wheel_radius_m: float = 0.0745):
    """``n`` seeded points inside the table's range, off the DoE levels in both coordinates."""
    if n < 1:
        raise InputError(f"--points must be at least 1, got {n}")
    rng = np.random.default_rng(seed)
    vb, hb = table.vc_m_s, table.ho_m
    doe_ho = np.array(DOE_HO_PCT_WR) / 100.0 * wheel_radius_m
    tol_v = 0.02 * (vb[-1] - vb[0])
    tol_h = 0.02 * (hb[-1] - hb[0])
    out = []
    for _ in range(1000 * n):
        v = rng.uniform(vb[0], vb[-1])
        h = rng.uniform(hb[0], hb[-1])
        if np.min(np.abs(v - np.array(DOE_VC_M_S))) > tol_v and np.min(np.abs(h - doe_ho)) > tol_h:
            out.append((v, h))
            if len(out) == n:
                break
    if len(out) < n:
        raise InputError("the table's range leaves no room off the DoE levels; widen it")
    a = np.array(out)
    return a[:, 0], a[:, 1]


def _predict(fits, table, vc, ho, cav, tau):
    """Surrogate predictions at the points: from the fits, else from the table's columns."""
    pred = {}
    if fits is not None:
        from surrogate.optimise.fits import PITCH, check_fits

        pitch = check_fits(fits)
        for m in METRICS:
            name = pitch if m == PITCH else m
            vals = []
            for v, h, c, t in zip(vc, ho, cav, tau, strict=True):
                cols = {"vc_m_s": v, "cav_ns_mm": c, "tau_nm": t}
                X = [[cols[k] for k in fits.variables(name)]]
                vals.append(float(np.asarray(fits.predict(name, float(h), X))[0]))
            pred[m] = np.array(vals)
        return pred, "fits"
    for m in METRICS:
        pred[m] = lookup(table.grid(m).astype(float), table.vc_m_s, table.ho_m, vc, ho, 0.0)
    return pred, "table"


def _stats(x):
    x = np.asarray(x, float)
    x = x[np.isfinite(x)]
    if x.size == 0:
        return {"mean": math.nan, "median": math.nan, "fraction_improved": math.nan}
    return {"mean": float(x.mean()), "median": float(np.median(x)),
            "fraction_improved": float((x > 0).mean())}


def verify_table(table, n: int = 20, seed: int = 0, sim_config=None, fits=None,
                 simulate=None) -> VerifyReport:
    """Simulate ``n`` seeded points with the table and with the baseline.

    Parameters
    ----------
    table : CrossingTable
    n, seed : int
        Number of points and the seed that draws them.
    sim_config : SimConfig, optional
        Simulator configuration.
    fits : FitSet-like, optional
        Surrogates whose predictions are compared with the simulation (without
        them, the table's own predicted columns are interpolated).
    simulate : callable, optional
        ``simulate(trial: dict, config) -> dict``; default
        :func:`surrogate.sim.simulate_row`.
    """
    check_seed(seed)
    check_table(table)
    if simulate is None:
        from surrogate.sim import simulate_row as simulate
    if sim_config is None:
        from surrogate.sim.config import SimConfig

        sim_config = SimConfig()
    r = sim_config.vehicle.wheel_radius_m
    vc, ho = verify_points(table, n, seed, r)
    cav_fb, _ = fallbacks(table)
    cav = lookup(table.grid("cav_ns_mm").astype(float), table.vc_m_s, table.ho_m, vc, ho, cav_fb)
    tau = lookup(table.grid("tau_nm").astype(float), table.vc_m_s, table.ho_m, vc, ho, 0.0)
    lim = sim_config.drive.motor_torque_limit_nm
    tau = np.clip(tau, -lim, lim)
    cav_base = float(table.meta.get("config", {}).get("damper", {}).get("cav_max_ns_mm", cav_fb))
    pred, source = _predict(fits, table, vc, ho, cav, tau)
    rows = []
    for k in range(vc.size):
        t_row = simulate({"ho_m": float(ho[k]), "vc_m_s": float(vc[k]),
                          "cav_ns_mm": float(cav[k]), "tau_nm": float(tau[k])}, sim_config)
        b_row = simulate({"ho_m": float(ho[k]), "vc_m_s": float(vc[k]),
                          "cav_ns_mm": cav_base, "tau_nm": None}, sim_config)
        row = {"vc_m_s": vc[k], "ho_m": ho[k], "cav_ns_mm": cav[k], "tau_nm": tau[k],
               "cav_baseline_ns_mm": cav_base, "status": t_row.get("status"),
               "status_baseline": b_row.get("status"),
               "crossed": bool(t_row.get("crossed")),
               "crossed_baseline": bool(b_row.get("crossed")),
               "dxw_exceeds_limit": bool(t_row.get("dxw_exceeds_limit")),
               "dxw_exceeds_limit_baseline": bool(b_row.get("dxw_exceeds_limit"))}
        for m in METRICS:
            row[f"{m}"] = float(t_row.get(m, math.nan))
            row[f"{m}_baseline"] = float(b_row.get(m, math.nan))
            row[f"{m}_predicted"] = float(pred[m][k])
        rows.append(row)
        log.info("point %d/%d: vc %.3g m/s, hO %.4g m, status %s / %s", k + 1, vc.size, vc[k],
                 ho[k], row["status"], row["status_baseline"])
    df = pd.DataFrame(rows)
    df["improvement_delta_ec_j"] = df["delta_ec_j_baseline"] - df["delta_ec_j"]
    df["improvement_abs_pitch_rate_t2_rad_s"] = (df["pitch_rate_t2_rad_s_baseline"].abs()
                                                 - df["pitch_rate_t2_rad_s"].abs())
    df["improvement_cdwo_s"] = df["cdwo_s"] - df["cdwo_s_baseline"]
    for m in METRICS:
        df[f"error_{m}"] = df[m] - df[f"{m}_predicted"]
    ok = (df["status"] == "ok") & (df["status_baseline"] == "ok")
    perr = {}
    for m in METRICS:
        e = df.loc[df["status"] == "ok", f"error_{m}"].to_numpy(float)
        ref = df.loc[df["status"] == "ok", m].abs().to_numpy(float)
        e_ok = e[np.isfinite(e)]
        perr[m] = {"mean": float(e_ok.mean()) if e_ok.size else math.nan,
                   "mean_abs": float(np.abs(e_ok).mean()) if e_ok.size else math.nan,
                   "rel_mean_abs": float(np.abs(e_ok).mean() / max(np.nanmean(ref), 1e-300))
                   if e_ok.size else math.nan}
    summary = {
        "n_points": int(vc.size), "seed": int(seed), "prediction_source": source,
        "n_failed": int((~ok).sum()),
        "improvement": {
            "delta_ec_j": _stats(df.loc[ok, "improvement_delta_ec_j"]),
            "abs_pitch_rate_t2_rad_s": _stats(df.loc[ok, "improvement_abs_pitch_rate_t2_rad_s"]),
            "cdwo_s": _stats(df.loc[ok, "improvement_cdwo_s"]),
        },
        "crossed_table": float(df["crossed"].mean()),
        "crossed_baseline": float(df["crossed_baseline"].mean()),
        "dxw_exceeded_table": float(df["dxw_exceeds_limit"].mean()),
        "dxw_exceeded_baseline": float(df["dxw_exceeds_limit_baseline"].mean()),
        "prediction_error": perr,
        "baseline": f"c_AV = {cav_base:g} N s/mm (maximum damping), hold-speed torque",
    }
    return VerifyReport(df, summary)
