"""How close flexible surrogates, fitted on the same trials, get to the closed loop.

Run: python benchmarks/bench_surrogate_ceiling.py VERIFY.csv DATASET.csv [DATASET.csv ...]
                                  [--extra DATASET.csv ...] [--seed 0]
VERIFY.csv is the per-point file of ``surrogate verify`` (the simulated
closed-loop metrics, the decisions and the fits' predictions); the datasets
are DoE datasets (``surrogate doe`` output). Two models that do not share the
polynomials' structure are fitted on every ``"ok"`` trial of the datasets, over
(hO / wheel radius, vc, c_AV, tau, hold-speed flag) jointly, hO continuous:
an extremely randomised forest (``sklearn.ensemble.ExtraTreesRegressor``, 300
trees) and a Gaussian process with an anisotropic RBF kernel and a white-noise
term (``GaussianProcessRegressor``, inputs standardised, up to 1600 trials).
Each predicts the closed-loop points at the decisions the closed loop took,
and the script prints, per metric, the closed-loop prediction error (mean
absolute error over mean absolute simulated value, as ``surrogate verify``
reports it) of the fits next to these two; the landing pitch is fitted and
compared on the landings on wheels only, as the fits and ``surrogate verify``
do. With ``--extra`` it repeats the
fit with the extra datasets added, to show what more data buys. For CDWO it
also fits a regime-split surrogate: a forest classifier of creep (CDWO over
``CREEP_S``) and a forest per regime (the rolling one on log CDWO), the
prediction taken from the regime the classifier finds more likely. With
``--fits`` it also evaluates the fits at the five heights and interpolates
between them in other ways than the surfaces' linear one (monotone cubic
PCHIP, Akima, natural cubic spline, nearest height).

Example, the main job's campaign and then 1200 more trials at continuous heights
(``benchmarks/designs/dense_constant.toml``, ``dense_hold.toml``, run with
``surrogate doe``, about 3.5 min on 2 workers)::

    python benchmarks/bench_surrogate_ceiling.py runs/paper/verify/verify.csv \\
        runs/paper/doe/dataset.csv runs/paper/doe/campaign.csv \\
        --extra dense_constant.csv dense_hold.csv --fits runs/paper/fit/fits.json
"""

import argparse
import math
import warnings

import numpy as np
import pandas as pd
from scipy.interpolate import Akima1DInterpolator, CubicSpline, PchipInterpolator
from sklearn.ensemble import ExtraTreesClassifier, ExtraTreesRegressor
from sklearn.exceptions import ConvergenceWarning
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel
from sklearn.preprocessing import StandardScaler

from surrogate.sim.config import SimConfig
from surrogate.surfaces.dataset import lands_on_wheels

METRICS = ("delta_ec_j", "pitch_rate_t2_rad_s", "cdwo_s", "dxw_max_m", "landing_pitch_deg")
#: A wheel-obstacle contact longer than this is a creep up the face, not a roll over the edge.
CREEP_S = 0.05
GP_MAX_TRIALS = 1600


def _inputs(df: pd.DataFrame, radius_m: float) -> np.ndarray:
    hold = df["torque_policy"].eq("hold-speed").to_numpy()
    tau = np.where(hold, 0.0, pd.to_numeric(df["tau_nm"], errors="coerce").fillna(0.0))
    return np.column_stack([df["ho_m"] / radius_m, df["vc_m_s"], df["cav_ns_mm"], tau,
                            hold.astype(float)])


def _error(actual, predicted) -> float:
    keep = np.isfinite(actual) & np.isfinite(predicted)
    return float(np.abs(actual[keep] - predicted[keep]).mean() / np.abs(actual[keep]).mean())


def _models(seed: int, n: int):
    yield "forest", ExtraTreesRegressor(n_estimators=300, random_state=seed, n_jobs=1)
    if n <= GP_MAX_TRIALS:
        kernel = ConstantKernel(1.0) * RBF(np.ones(5)) + WhiteKernel(0.1)
        yield "GP", GaussianProcessRegressor(kernel, normalize_y=True, random_state=seed)


def _landed(df: pd.DataFrame, m: str) -> np.ndarray:
    """Rows a metric is compared on: all, but for the landing pitch the landings on wheels
    (as the fits and ``surrogate verify`` do)."""
    if m != "landing_pitch_deg" or "lands_on_wheels" not in df:
        return np.ones(len(df), bool)
    return lands_on_wheels(df).to_numpy(bool)


def _regime_split(train, closed, radius_m, seed) -> None:
    y = pd.to_numeric(train["cdwo_s"], errors="coerce").to_numpy(float)
    keep = np.isfinite(y)
    X, y = _inputs(train, radius_m)[keep], y[keep]
    creep = y > CREEP_S
    Xc, a = _inputs(closed, radius_m), closed["cdwo_s"].to_numpy(float)
    if creep.sum() < 2 or (~creep).sum() < 2:
        return
    classifier = ExtraTreesClassifier(n_estimators=300, random_state=seed).fit(X, creep)
    rolling = ExtraTreesRegressor(n_estimators=300, random_state=seed).fit(
        X[~creep], np.log(y[~creep]))
    creeping = ExtraTreesRegressor(n_estimators=300, random_state=seed).fit(X[creep], y[creep])
    likely = classifier.predict_proba(Xc)[:, 1] > 0.5
    pred = np.where(likely, creeping.predict(Xc), np.exp(rolling.predict(Xc)))
    hit = int((likely & (a > CREEP_S)).sum())
    print(f"  cdwo_s regime split: {_error(a, pred):.1%} ({int(creep.sum())} creeping trials; "
          f"{hit} of the {int((a > CREEP_S).sum())} creeping points and "
          f"{int((likely & (a <= CREEP_S)).sum())} others predicted to creep)")


def _row(label, train, closed, radius_m, seed):
    Xc = _inputs(closed, radius_m)
    cells = []
    for m in METRICS:
        y = pd.to_numeric(train[m], errors="coerce").to_numpy(float)
        keep = np.isfinite(y) & _landed(train, m)
        X = _inputs(train, radius_m)[keep]
        scaler = StandardScaler().fit(X)
        at = _landed(closed, m)
        errs = {}
        for name, model in _models(seed, int(keep.sum())):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", ConvergenceWarning)
                model.fit(scaler.transform(X), y[keep])
            errs[name] = _error(closed[m].to_numpy(float)[at],
                                model.predict(scaler.transform(Xc[at])))
        cells.append(errs)
    print(f"{label}: {len(train)} trials")
    _regime_split(train, closed, radius_m, seed)
    for m, errs in zip(METRICS, cells, strict=True):
        at = _landed(closed, m)
        fits = _error(closed[m].to_numpy(float)[at],
                      closed[f"{m}_predicted"].to_numpy(float)[at]) \
            if f"{m}_predicted" in closed else float("nan")
        others = "  ".join(f"{k} {v:7.1%}" for k, v in errs.items())
        print(f"  {m:22s} fits {fits:7.1%}  {others}")


def _between_heights(fits_path, closed) -> None:
    from surrogate.optimise.fits import load_fits

    fits = load_fits(fits_path)
    levels = np.asarray(fits.ho_levels_m, float)
    schemes = {
        "linear": lambda y, h: np.interp(h, levels, y),
        "PCHIP": lambda y, h: PchipInterpolator(levels, y)(h),
        "Akima": lambda y, h: Akima1DInterpolator(levels, y)(h),
        "natural spline": lambda y, h: CubicSpline(levels, y, bc_type="natural")(h),
        "nearest": lambda y, h: y[np.argmin(np.abs(levels - h))],
    }
    print("between the fitted heights, other interpolations of the fits:")
    for m in METRICS[:4]:
        got = {k: [] for k in schemes}
        for r in closed.itertuples():
            tau = float(r.tau_nm)
            name = m + "@tau" if math.isfinite(tau) else m
            cols = {"vc_m_s": r.vc_m_s, "cav_ns_mm": r.cav_ns_mm, "tau_nm": tau}
            X = [[cols[k] for k in fits.variables(name)]]
            y = np.array([float(fits.predict(name, float(h), X)[0]) for h in levels])
            for k, f in schemes.items():
                got[k].append(float(f(y, float(r.ho_m))))
        a = closed[m].to_numpy(float)
        cells = "  ".join(f"{k} {_error(a, np.array(v)):7.1%}" for k, v in got.items())
        print(f"  {m:22s} {cells}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("verify")
    ap.add_argument("datasets", nargs="+")
    ap.add_argument("--extra", nargs="*", default=[])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--fits")
    args = ap.parse_args()
    radius_m = SimConfig().vehicle.wheel_radius_m
    closed = pd.read_csv(args.verify)
    closed = closed[closed["status"] == "ok"].reset_index(drop=True)
    print(f"{len(closed)} closed-loop points; prediction error = mean |error| / "
          "mean |simulated|")

    def read(paths):
        df = pd.concat([pd.read_csv(p) for p in paths], ignore_index=True)
        return df[df["status"] == "ok"].reset_index(drop=True)

    if args.fits:
        _between_heights(args.fits, closed)
    _row("the datasets", read(args.datasets), closed, radius_m, args.seed)
    if args.extra:
        _row("with the extra datasets", read(args.datasets + args.extra), closed, radius_m,
             args.seed)


if __name__ == "__main__":
    main()
