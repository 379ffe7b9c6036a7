"""Per-height fitting of a DoE dataset (what ``surrogate fit`` does).

For every obstacle height ``hO`` of the dataset (its distinct ``ho_m``
values) the trials of status ``"ok"`` are fitted; the others are excluded
and counted. The metrics and their default models:

============================  ==========================  =================
metric                        variables                   model
============================  ==========================  =================
``delta_ec_j``                vc_m_s, cav_ns_mm           poly21 (eq. 2)
``pitch_rate_t2_rad_s``       vc_m_s, cav_ns_mm           poly32 (eq. 3)
``cdwo_s``                    vc_m_s, cav_ns_mm           poly23 (eq. 4)
``dxw_max_m``                 vc_m_s, cav_ns_mm           best CV of poly11..poly33
``landing_pitch_deg``         vc_m_s, cav_ns_mm           best CV (if present)
``pitch_rate_ballistic_rad_s``  vc_m_s, cav_ns_mm         poly32 (if present)
``<metric>@tau``              vc_m_s, cav_ns_mm, tau_nm   poly321 (pitch), CV
============================  ==========================  =================

When the data has a torque factor (constant-torque trials at two or more
torques) every metric is also fitted as a torque-aware ``<metric>@tau``
model: the pitch rate with the reference form poly321, the others with the
best cross-validated candidate of poly111..poly331. Its ``tau_nm`` is the
mean wheel torque applied over ``[t1, t2]`` (column ``tau_mean_nm``) and it
uses every ``"ok"`` trial of its height (a hold-speed trial is a point at its
mean torque: at the highest obstacles few constant-torque trials cross). The
two-variable models then use the hold-speed trials only (the paper's
protocol), if there are any: they are the hold-speed policy's surfaces.
``nonnegative`` constrains the two-variable models only.
``landing_pitch_deg`` is fitted when the dataset has the
column, on the trials that landed on their wheels (finite value, and
``lands_on_wheels`` true when the dataset has that column): the landing
pitch of a landing, not the angle at which a tumbling body first touches
the ground; whether it tips over is the tip-over classifier's
(:mod:`surrogate.surfaces.outcomes`).
``pitch_rate_ballistic_rad_s`` (the rotation the vehicle keeps through its
flight where it flies, else the pitch rate at t2: the paper's δ̇ as the
optimiser uses it) is fitted when the dataset has the column, with equation
3's form.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
import pandas as pd

from surrogate.errors import InputError
from surrogate.sim.columns import STATUSES
from surrogate.surfaces._checks import check_finite
from surrogate.surfaces.crossval import kfold_rmse, kfold_splits, loo_rmse_bruteforce
from surrogate.surfaces.estimator import PolynomialSurface
from surrogate.surfaces.record import SurfaceFit
from surrogate.surfaces.selection import (
    CANDIDATE_MODELS,
    TAU_CANDIDATE_MODELS,
    best_model,
    compare_models,
)
from surrogate.surfaces.stats import q_square

__all__ = [
    "METRICS",
    "TAU_METRIC",
    "VARIABLES",
    "TAU_VARIABLES",
    "OPTIONAL_METRICS",
    "lands_on_wheels",
    "TAU_SUFFIX",
    "tau_metric",
    "base_metric",
    "is_tau_metric",
    "DEFAULT_MODELS",
    "CV_CHOICE",
    "PreparedData",
    "prepare_dataset",
    "fit_levels",
]

logger = logging.getLogger(__name__)

METRICS = ("delta_ec_j", "pitch_rate_t2_rad_s", "cdwo_s", "dxw_max_m")
TAU_METRIC = "pitch_rate_t2_rad_s@tau"
#: Metrics fitted when the dataset has their column (trials with NaN skipped).
OPTIONAL_METRICS = ("landing_pitch_deg", "pitch_rate_ballistic_rad_s")
#: Suffix of a torque-aware model's name.
TAU_SUFFIX = "@tau"
VARIABLES = ("vc_m_s", "cav_ns_mm")
TAU_VARIABLES = ("vc_m_s", "cav_ns_mm", "tau_nm")
TAU_DATA_COLUMN = "tau_mean_nm"
#: Model value meaning "the best cross-validated candidate".
CV_CHOICE = "cv"
DEFAULT_MODELS = {
    "delta_ec_j": "poly21",
    "pitch_rate_t2_rad_s": "poly32",
    "cdwo_s": "poly23",
    "dxw_max_m": CV_CHOICE,
    TAU_METRIC: "poly321",
    "landing_pitch_deg": CV_CHOICE,
    "pitch_rate_ballistic_rad_s": "poly32",
    "pitch_rate_ballistic_rad_s@tau": "poly321",
    **{m + "@tau": CV_CHOICE for m in ("delta_ec_j", "cdwo_s", "dxw_max_m",
                                       "landing_pitch_deg")},
}
#: The paper's (or, for the tau model, our default) form of each metric.
REFERENCE_MODELS = {
    "delta_ec_j": "poly21",
    "pitch_rate_t2_rad_s": "poly32",
    "cdwo_s": "poly23",
    TAU_METRIC: "poly321",
}
_LEVEL_DECIMALS = 9
#: Plausible range of every fitted column of an "ok" trial: (low, high, unit); a value
#: outside is a corrupt or absurd row (a speed or a height must also be > 0).
PLAUSIBLE = {
    "ho_m": (0.0, 10.0, "m"),
    "vc_m_s": (0.0, 1e3, "m/s"),
    "cav_ns_mm": (0.0, 1e4, "N s/mm"),
    TAU_DATA_COLUMN: (-1e4, 1e4, "N m"),
    "delta_ec_j": (-1e7, 1e7, "J"),
    "pitch_rate_t2_rad_s": (-1e5, 1e5, "rad/s"),
    "pitch_rate_ballistic_rad_s": (-1e5, 1e5, "rad/s"),
    "cdwo_s": (-1e4, 1e4, "s"),
    "dxw_max_m": (-1e2, 1e2, "m"),
}
_POSITIVE = ("ho_m", "vc_m_s")


def tau_metric(metric: str) -> str:
    """Name of the torque-aware model of ``metric``."""
    return metric if metric.endswith(TAU_SUFFIX) else metric + TAU_SUFFIX


def base_metric(metric: str) -> str:
    """The dataset column a (torque-aware or not) model predicts."""
    return metric.split("@")[0]


def is_tau_metric(metric: str) -> bool:
    """Whether ``metric`` is a torque-aware model (variables vc, c_AV, tau)."""
    return metric.endswith(TAU_SUFFIX)


def lands_on_wheels(df: pd.DataFrame) -> pd.Series:
    """Whether each row's ``lands_on_wheels`` flag is true (bool, 0/1 or 'True'/'False')."""
    flags = df["lands_on_wheels"]
    if flags.dtype == bool:
        return flags
    return flags.astype(str).str.strip().str.lower().isin(("true", "1", "1.0"))


def _check_plausible(ok: pd.DataFrame, col: str) -> None:
    if col not in PLAUSIBLE:
        return
    lo, hi, unit = PLAUSIBLE[col]
    v = ok[col].to_numpy(dtype=float)
    bad = (v < lo) | (v > hi) | ((v <= lo) if col in _POSITIVE else False)
    if bad.any():
        i = int(np.argmax(bad))
        rule = f"({lo:g}, {hi:g}]" if col in _POSITIVE else f"[{lo:g}, {hi:g}]"
        raise InputError(
            f"column {col} = {v[i]:g} {unit} (row {ok.index[i]}) is outside the plausible "
            f"range {rule} {unit} of a trial of status 'ok'; fix or drop that row"
        )


@dataclass(frozen=True)
class PreparedData:
    """A validated dataset split into what each model fits.

    Attributes
    ----------
    ok : pandas.DataFrame
        Trials of status ``"ok"`` with a ``level_m`` column (rounded ``ho_m``).
    n_rows : int
    excluded : dict
        Status -> number of excluded trials.
    excluded_by_height : dict
        Height -> number of excluded trials.
    ho_levels_m : ndarray
    has_torque_factor : bool
    dxw_limit_m : float
    metrics : tuple of str
    """

    ok: pd.DataFrame
    n_rows: int
    excluded: dict
    excluded_by_height: dict
    ho_levels_m: np.ndarray
    has_torque_factor: bool
    dxw_limit_m: float
    metrics: tuple

    def rows_for(self, metric: str, ho_m: float) -> pd.DataFrame:
        """The trials a metric is fitted on at one height."""
        at = self.ok[self.ok.level_m == ho_m]
        col = base_metric(metric)
        if is_tau_metric(metric):
            frame = at
        elif not self.has_torque_factor:
            frame = at
        else:
            hold = at[at.torque_policy.astype(str) == "hold-speed"]
            frame = hold if len(hold) else at
        return frame[np.isfinite(frame[col].to_numpy(dtype=float))]

    def design_box(self) -> dict:
        """``{variable: (low, high)}`` over the ``"ok"`` trials (``tau_nm`` with a torque
        factor)."""
        ok = self.ok
        box = {v: (float(ok[v].min()), float(ok[v].max())) for v in VARIABLES}
        if self.has_torque_factor:
            box["tau_nm"] = (float(ok[TAU_DATA_COLUMN].min()), float(ok[TAU_DATA_COLUMN].max()))
        return box

    def level_boxes(self) -> list:
        """The range of each variable among the crossing trials of every height: a height
        whose fast trials did not cross has a smaller box than the design."""
        boxes = []
        for h in self.ho_levels_m:
            grp = self.ok[np.isclose(self.ok["level_m"], h)]
            boxes.append({"ho_m": float(h), **{
                v: [float(grp[v].min()), float(grp[v].max())] for v in VARIABLES}})
        return boxes

    def source_info(self) -> dict:
        """Row counts of the dataset: all, ``"ok"``, and excluded by status."""
        return {
            "n_rows": int(self.n_rows),
            "n_ok": int(len(self.ok)),
            "excluded": dict(sorted(self.excluded.items())),
            "n_excluded": int(sum(self.excluded.values())),
        }

    def design(self, metric: str, frame: pd.DataFrame):
        """``(X, y)`` of a metric on some trials (X with column names)."""
        if is_tau_metric(metric):
            X = frame[["vc_m_s", "cav_ns_mm", TAU_DATA_COLUMN]]
            y = frame[base_metric(metric)]
        else:
            X = frame[list(VARIABLES)]
            y = frame[metric]
        return X, y.to_numpy(dtype=float)


def _need(df: pd.DataFrame, columns, why: str) -> None:
    for col in columns:
        if col not in df.columns:
            raise InputError(
                f"dataset has no column {col!r} ({why}); expected the columns of "
                f"surrogate.sim.columns.DATASET_COLUMNS"
            )


def prepare_dataset(df: pd.DataFrame, metrics=METRICS) -> PreparedData:
    """Validate a dataset and keep the trials of status ``"ok"``.

    Raises
    ------
    InputError
        Missing column, unknown status, NaN in a fitted column of an ``"ok"``
        trial, no ``"ok"`` trial, or several values of ``dxw_limit_m``.
    """
    if not isinstance(df, pd.DataFrame):
        raise InputError(f"dataset must be a pandas DataFrame, got {type(df).__name__}")
    metrics = tuple(metrics)
    for m in metrics:
        if m not in METRICS:
            raise InputError(f"metric {m!r} is not one of {', '.join(METRICS)}")
    _need(df, ("ho_m", "vc_m_s", "cav_ns_mm"), "a DoE factor")
    _need(df, ("status",), "trial status; only 'ok' trials are fitted")
    _need(df, metrics, "a fitted metric")
    _need(df, ("dxw_limit_m",), "the constraint limit 8/3 dL")
    status = df["status"].astype(str)
    unknown = sorted(set(status) - set(STATUSES))
    if unknown:
        raise InputError(
            f"column status has unknown value {unknown[0]!r}; allowed: {', '.join(STATUSES)}"
        )
    ok = df[status == "ok"].copy()
    if ok.empty:
        raise InputError(
            f"dataset has no trial of status 'ok' among {len(df)} rows; nothing to fit"
        )
    excluded_rows = df[status != "ok"]
    has_torque = False
    if "torque_policy" in df.columns:
        const = ok[ok.torque_policy.astype(str) == "constant"]
        if len(const):
            _need(df, ("tau_nm",), "torque of constant-torque trials")
            has_torque = np.unique(const["tau_nm"].dropna().to_numpy(float)).size >= 2
    fitted_cols = ["ho_m", "vc_m_s", "cav_ns_mm", *metrics]
    if has_torque:
        _need(df, (TAU_DATA_COLUMN,), "tau of the torque-aware pitch-rate model")
        fitted_cols += [TAU_DATA_COLUMN, "pitch_rate_t2_rad_s"]
    for col in dict.fromkeys(fitted_cols):
        values = pd.to_numeric(ok[col], errors="coerce")
        if values.isna().any() and not ok[col].isna().all():
            bad = ok.index[values.isna() & ok[col].notna()]
            if len(bad):
                raise InputError(
                    f"column {col} has a non-numeric value {ok.loc[bad[0], col]!r} "
                    f"(row {bad[0]}); fix the dataset"
                )
        ok[col] = values
        check_finite(ok[col].to_numpy(), col, where="in trials of status 'ok'")
        _check_plausible(ok, col)
    limits = pd.to_numeric(df["dxw_limit_m"], errors="coerce").dropna().unique()
    if limits.size != 1:
        raise InputError(
            f"column dxw_limit_m must hold one value (8/3 dL) in every row, got "
            f"{limits.size} distinct values ({', '.join(f'{v:g}' for v in limits[:3])})"
        )
    if not (np.isfinite(limits[0]) and 0 < limits[0] <= PLAUSIBLE["dxw_max_m"][1]):
        raise InputError(f"column dxw_limit_m must be a positive length in m, got "
                         f"{limits[0]:g}; fix the dataset")
    if "landing_pitch_deg" in ok.columns and "lands_on_wheels" in ok.columns:
        # a vehicle that tipped over, or struck the terrain with its body, did not land:
        # the probability of that is the tip-over classifier's, not this surface's
        ok["landing_pitch_deg"] = pd.to_numeric(ok["landing_pitch_deg"], errors="coerce").where(
            lands_on_wheels(ok))
    optional = tuple(m for m in OPTIONAL_METRICS
                     if m in ok.columns and m not in metrics
                     and np.isfinite(pd.to_numeric(ok[m], errors="coerce")).sum() > 0)
    for m in optional:
        ok[m] = pd.to_numeric(ok[m], errors="coerce")
    ok["level_m"] = ok["ho_m"].round(_LEVEL_DECIMALS)
    levels = np.sort(ok["level_m"].unique())
    ex_levels = pd.to_numeric(excluded_rows["ho_m"], errors="coerce").round(_LEVEL_DECIMALS)
    return PreparedData(
        ok=ok,
        n_rows=len(df),
        excluded={str(k): int(v) for k, v in excluded_rows["status"].value_counts().items()},
        excluded_by_height={float(k): int(v) for k, v in ex_levels.value_counts().items()},
        ho_levels_m=levels,
        has_torque_factor=bool(has_torque),
        dxw_limit_m=float(limits[0]),
        metrics=metrics + optional + (
            tuple(tau_metric(m) for m in metrics + optional) if has_torque else ()),
    )


def _fit_one(data, metric, h, model, *, splits, normalize, robust, nonnegative, scores):
    frame = data.rows_for(metric, h)
    X, y = data.design(metric, frame)
    where = f"{metric} at ho_m = {h:g} m"
    est = PolynomialSurface(
        model,
        normalize=normalize,
        robust=robust,
        prediction_min=0.0 if metric in nonnegative else None,
    )
    try:
        est.fit(X, y)
    except InputError as exc:
        raise InputError(f"{where}: {exc}") from None
    loo = est.loo_rmse_
    if robust != "off" or est.prediction_min is not None:
        try:
            loo = loo_rmse_bruteforce(est, X, y)
        except InputError as exc:
            logger.warning("%s: loo_rmse is undefined (%s)", where, exc)
            loo = float("inf")
    try:
        cv = kfold_rmse(est, X, y, splits=splits)
    except InputError as exc:
        logger.warning("%s: cv_rmse is undefined (%s)", where, exc)
        cv = float("nan")
    low, high = est.confint(0.95)
    variables = TAU_VARIABLES if is_tau_metric(metric) else VARIABLES
    prefix = {"delta_ec_j": "e", "pitch_rate_t2_rad_s": "p", "cdwo_s": "d"}.get(
        base_metric(metric), "p")
    names = est.terms_.with_prefix(prefix).names
    options = {"normalize": bool(normalize), "robust": robust,
               "prediction_min": est.prediction_min}
    if est.prediction_min is not None:
        options["n_active_shape"] = int(est.n_active_shape_)
    return SurfaceFit(
        metric=metric,
        ho_m=float(h),
        model=est.terms_.name,
        variables=variables,
        names=names,
        exponents=est.exponents_,
        coefficients=est.coef_,
        ci95_low=low,
        ci95_high=high,
        sse=est.sse_,
        rsquare=est.rsquare_,
        dfe=est.dfe_,
        adjrsquare=est.adjrsquare_,
        rmse=est.rmse_,
        cv_rmse=cv,
        loo_rmse=loo,
        q2=q_square(loo**2 * len(y), y) if np.isfinite(loo) else float("nan"),
        n=est.n_,
        n_excluded=int(data.excluded_by_height.get(float(h), 0)),
        basis_center=est.center_,
        basis_scale=est.scale_,
        covariance=est.cov_normalized_,
        options=options,
        selection=scores,
    ), (X.to_numpy(dtype=float), y)


def fit_levels(data: PreparedData, *, seed=0, cv_folds=5, models=None, normalize=True,
               robust="off", nonnegative=(), select=True, gp=False):
    """Fit every metric at every height.

    Returns
    -------
    fits : list of SurfaceFit
    frames : dict
        ``(metric, ho_m) -> (X, y)`` of the fitted points.
    """
    chosen = dict(DEFAULT_MODELS)
    for key, value in (models or {}).items():
        if key not in DEFAULT_MODELS:
            raise InputError(
                f"models has unknown metric {key!r}; use one of {', '.join(DEFAULT_MODELS)}"
            )
        chosen[key] = value
    for m in nonnegative:
        if m not in METRICS:
            raise InputError(f"nonnegative metric {m!r} is not one of {', '.join(METRICS)}")
    fits, frames = [], {}
    for h in data.ho_levels_m:
        for metric in data.metrics:
            frame = data.rows_for(metric, h)
            X, y = data.design(metric, frame)
            if len(y) < cv_folds:
                raise InputError(
                    f"ho_m = {h:g} m has only {len(y)} trial{'s' if len(y) != 1 else ''} "
                    f"to fit {metric} on, fewer than the {cv_folds} cross-validation folds; "
                    "add trials at that height or drop its rows"
                )
            try:
                splits = kfold_splits(len(y), cv_folds, seed)
            except InputError as exc:
                raise InputError(f"{metric} at ho_m = {h:g} m: {exc}") from None
            model = chosen[metric]
            candidates = TAU_CANDIDATE_MODELS if is_tau_metric(metric) else CANDIDATE_MODELS
            scores = {}
            if select or model == CV_CHOICE:
                scores = compare_models(X, y, candidates, splits=splits, gp=gp, seed=seed)
            if model == CV_CHOICE:
                model = best_model(scores)
                if model is None:
                    raise InputError(
                        f"{metric} at ho_m = {h:g} m: no candidate model can be "
                        f"cross-validated on {len(y)} points; give a model explicitly"
                    )
            fit, xy = _fit_one(data, metric, h, model, splits=splits, normalize=normalize,
                               robust=robust, nonnegative=tuple(nonnegative), scores=scores)
            fits.append(fit)
            frames[(metric, float(h))] = xy
    return fits, frames
