"""The decision models on a study's data: CV scores, fit time, closed-loop error and coverage.

Run: python benchmarks/bench_decision.py [--run RUN_DIR] [--seed 0] [--cv-folds 5]

RUN_DIR (default ``/work/main/runs/paper``) holds ``doe/dataset.csv``,
``doe/campaign.csv`` (concatenated, as the fit stage does) and
``verify/verify.csv`` (the closed-loop points). Prints the out-of-fold MAE
of every candidate per metric and the chosen one, the fit time, the time of
one prediction on 1000 points, and per metric the closed-loop prediction
error (mean absolute error over mean absolute simulated value, as
``surrogate verify`` reports it; the landing pitch as an MAE in degrees, on
the landings on wheels) of the polynomials next to the decision models',
with the coverage of the closed-loop outcomes by the 95 % CV+ intervals,
overall and per band between consecutive fitted heights.
"""

import argparse
import json
import math
import time
from pathlib import Path

import numpy as np
import pandas as pd

from surrogate.surfaces.dataset import lands_on_wheels
from surrogate.surfaces.fitset import FitSet

METRICS = ("delta_ec_j", "pitch_rate_t2_rad_s", "cdwo_s", "dxw_max_m", "landing_pitch_deg")


def _closed_loop(fs, closed):
    """Per metric: (actual, polynomial, decision, low, high, ho) on the compared points."""
    out = {}
    for m in METRICS:
        if m not in fs.metrics:
            continue
        at = np.isfinite(closed[m].to_numpy(float))
        if m == "landing_pitch_deg":
            at &= lands_on_wheels(closed).to_numpy(bool)
        cols = {k: [] for k in ("a", "p", "d", "lo", "hi", "ho")}
        for r in closed[at].itertuples():
            const = r.torque_policy == "constant"
            name = m + "@tau" if const else m
            x = {"vc_m_s": r.vc_m_s, "cav_ns_mm": r.cav_ns_mm, "tau_nm": r.tau_nm}
            X = [[x[k] for k in fs.variables(name)]]
            lo, hi = fs.predict_interval(name, r.ho_m, X, 0.95, kind="conformal")
            for k, v in (("a", getattr(r, m)), ("p", fs.predict_reference(name, r.ho_m, X)[0]),
                         ("d", fs.predict(name, r.ho_m, X)[0]), ("lo", lo[0]), ("hi", hi[0]),
                         ("ho", r.ho_m)):
                cols[k].append(float(v))
        out[m] = {k: np.array(v) for k, v in cols.items()}
    return out


def _err(m, a, p):
    mae = float(np.mean(np.abs(a - p)))
    return f"{mae:6.2f} deg" if m == "landing_pitch_deg" else f"{mae / np.mean(np.abs(a)):6.1%}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--run", default="/work/main/runs/paper")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--cv-folds", type=int, default=5)
    args = ap.parse_args()
    run = Path(args.run)
    df = pd.concat([pd.read_csv(run / "doe" / f) for f in ("dataset.csv", "campaign.csv")],
                   ignore_index=True)
    closed = pd.read_csv(run / "verify" / "verify.csv")
    closed = closed[closed["status"] == "ok"].reset_index(drop=True)
    settings = {"seed": args.seed, "cv_folds": args.cv_folds}
    if (run / "fit" / "fits.json").is_file():  # the run's own fit settings
        used = json.loads((run / "fit" / "fits.json").read_text())["info"]["settings"]
        settings.update(nonnegative=tuple(used["nonnegative"]), robust=used["robust"],
                        models=used["models"] or None, normalize=used["normalize"])
    print("fit settings:", settings)
    t = time.perf_counter()
    FitSet.fit_dataset(df, **settings)
    t_poly = time.perf_counter() - t
    t = time.perf_counter()
    fs = FitSet.fit_dataset(df, **settings, decision=True)
    t_dec = time.perf_counter() - t
    t = time.perf_counter()
    FitSet.from_dict(fs.to_dict())
    t_load = time.perf_counter() - t
    print(f"{len(df)} trials; fit {t_poly:.1f} s without, {t_dec:.1f} s with the decision "
          f"models; load (refit) {t_load:.1f} s")
    with pd.option_context("display.width", 200, "display.max_columns", 20):
        print(fs.decision_table().to_string(index=False, float_format="%.4g"))
        lv = fs.decision.level_table()
        print(lv.pivot_table(index=["metric", "ho_m"], columns="candidate",
                             values="cv_mae").to_string(float_format="%.4g"))
    grid = np.column_stack([np.linspace(6, 12, 1000), np.linspace(1, 3, 1000)])
    ho = float(fs.ho_levels_m.mean())
    for m in ("cdwo_s", "pitch_rate_t2_rad_s"):
        for name, X in ((m, grid), (m + "@tau", np.column_stack([grid, np.full(1000, 0.5)]))):
            if name not in fs.metrics:
                continue
            t = time.perf_counter()
            for _ in range(10):
                fs.predict(name, ho, X)
            print(f"predict {name} ({fs.decision.model_of(name)}) on 1000 points: "
                  f"{(time.perf_counter() - t) / 10 * 1e3:.1f} ms")
    print(f"{len(closed)} closed-loop points; error = mean |error| / mean |simulated| "
          "(landing pitch: MAE)")
    levels = fs.ho_levels_m
    for m, c in _closed_loop(fs, closed).items():
        inside = (c["a"] >= c["lo"]) & (c["a"] <= c["hi"])
        band = np.clip(np.searchsorted(levels, c["ho"]), 1, levels.size - 1)
        per = "  ".join(
            f"[{levels[b - 1]:.4f},{levels[b]:.4f}] {inside[band == b].mean():.0%} "
            f"(n={int((band == b).sum())})" for b in np.unique(band))
        print(f"  {m:22s} n={c['a'].size:3d} polynomial {_err(m, c['a'], c['p'])}  "
              f"decision ({fs.decision.model_of(m)}) {_err(m, c['a'], c['d'])}  "
              f"CV+ 95% coverage {inside.mean():.0%}; per band {per}")
    if not math.isfinite(t_dec):
        raise SystemExit(1)


if __name__ == "__main__":
    main()
