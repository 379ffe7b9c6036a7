"""Decision models: the surrogate of every metric chosen by cross-validation.

A :class:`DecisionSet` holds, per base metric (``delta_ec_j``, ``cdwo_s``,
...), one model over the pooled trials of every height (the feature matrix
of :data:`surrogate.surfaces.regime.FEATURES`), serving both the hold-speed
metric ``m`` and its constant-torque twin ``m@tau``. The candidates:

``"polynomial"``
    The paper's per-height polynomials (:class:`PooledPolynomial`, the forms
    the fit chose at each height) — the reference;
``"flexible"``
    A pooled extremely randomised forest;
``"regime"``
    A calibrated classifier of the regime and a forest per regime
    (:class:`RegimeRegressor`). For ``cdwo_s`` the regime is the physical one:
    a creep up the face (CDWO > ``CREEP_S``) or a roll over the edge (fitted
    on log CDWO). The other metrics have no regime label of their own in the
    data; theirs is the two-means split of the response (the pitch rate is
    bimodal, by whether the rear wheel's impact falls before or after ``t2``).
    The prediction is the more likely regime's value: the mean absolute error
    that selects the model is minimised by the median of the two-regime
    mixture, which is the likelier regime's value, while the probability-
    weighted mean falls between the modes, where no trial lies.

Selection rule: seeded k-fold cross-validation (the fit's ``cv_folds`` and
``seed``) over the pooled rows scores every candidate (out-of-fold MAE and
RMSE, overall and per height). The candidate of the lowest MAE is chosen,
unless its paired improvement over the polynomial (the mean of
``|e_polynomial| - |e_candidate|`` over the out-of-fold points) is within
``NOISE_SE`` standard errors of zero: then the polynomial stays.

The chosen model's CV+ intervals (jackknife+ after k-fold,
:class:`~surrogate.surfaces.cvplus.CVPlus`, equal to MAPIE's
``CrossConformalRegressor(method="plus")``) are available at the levels of
:data:`CONFORMAL_LEVELS` that the number of trials reaches. The payload stores
the training rows and the selection; loading refits the chosen models
(deterministic for the seed).
"""

from __future__ import annotations

import logging
import math

import numpy as np
import pandas as pd

from surrogate.errors import InputError
from surrogate.paper import WHEEL_RADIUS_M
from surrogate.surfaces.between import bracket
from surrogate.surfaces.calibration import Calibration
from surrogate.surfaces.cvplus import CVPlus
from surrogate.surfaces.dataset import TAU_SUFFIX, base_metric, is_tau_metric
from surrogate.surfaces.regime import (
    CREEP_S,
    PooledPolynomial,
    RegimeRegressor,
    flexible_model,
)
from surrogate.surfaces.terms import evaluate_polynomial

__all__ = ["CANDIDATES", "CONFORMAL_LEVELS", "NOISE_SE", "DecisionSet", "DecisionMixin",
           "check_decision_flag"]

logger = logging.getLogger(__name__)

CANDIDATES = ("polynomial", "flexible", "regime")
#: Levels the CV+ intervals are fitted at (``predict_interval(kind="conformal")``).
CONFORMAL_LEVELS = (0.5, 0.8, 0.9, 0.95, 0.99)
#: A candidate must beat the polynomial by more than this many standard errors.
NOISE_SE = 2.0
_COLUMNS = ("ho_m", "vc_m_s", "cav_ns_mm", "tau_nm", "hold_speed")
_LEVEL_TOL = 1e-9


def check_decision_flag(decision) -> bool:
    """``decision`` must be a bool (InputError otherwise)."""
    if not isinstance(decision, (bool, np.bool_)):
        raise InputError(f"decision must be true or false, got {decision!r}; pass "
                         "decision=True to fit the decision models")
    return bool(decision)


def training_rows(data) -> pd.DataFrame:
    """The pooled rows of a :class:`~surrogate.surfaces.dataset.PreparedData`."""
    ok = data.ok
    if data.has_torque_factor:
        hold = ok["torque_policy"].astype(str).eq("hold-speed").to_numpy()
        tau = np.where(hold, 0.0, pd.to_numeric(ok["tau_nm"], errors="coerce").fillna(0.0))
    else:
        hold, tau = np.ones(len(ok), bool), np.zeros(len(ok))
    rows = pd.DataFrame({"ho_m": ok["ho_m"].to_numpy(float),
                         "vc_m_s": ok["vc_m_s"].to_numpy(float),
                         "cav_ns_mm": ok["cav_ns_mm"].to_numpy(float),
                         "tau_nm": np.asarray(tau, float), "hold_speed": hold.astype(float)})
    for m in dict.fromkeys(base_metric(m) for m in data.metrics):
        rows[m] = pd.to_numeric(ok[m], errors="coerce").to_numpy(float)
    return rows


def _features(rows: pd.DataFrame, radius_m: float) -> np.ndarray:
    X = rows[list(_COLUMNS)].to_numpy(float).copy()
    X[:, 0] /= radius_m
    return X


def candidate(name: str, metric: str, forms: dict, seed: int):
    """The unfitted estimator of candidate ``name`` for base metric ``metric``."""
    if name == "polynomial":
        return PooledPolynomial(forms["hold"], forms["constant"],
                                nonnegative=bool(forms.get("nonnegative", False)))
    if name == "flexible":
        return flexible_model(seed)
    if metric == "cdwo_s":
        return RegimeRegressor(CREEP_S, log_low=True, random_state=seed)
    return RegimeRegressor(None, random_state=seed)


def _splits(n: int, folds: int, seed: int):
    from sklearn.model_selection import KFold

    return KFold(n_splits=folds, shuffle=True, random_state=seed)


def _out_of_fold(est, X, y, cv):
    from sklearn.base import clone

    pred = np.full(y.size, np.nan)
    for train, test in cv.split(X):
        pred[test] = clone(est).fit(X[train], y[train]).predict(X[test])
    return pred


def _num(x):
    x = float(x)
    return x if math.isfinite(x) else None


def _choose(errors: dict, metric: str = "", n: int = 0) -> str:
    """The selection rule of the module docstring, on out-of-fold errors."""
    maes = {k: float(np.mean(np.abs(e))) for k, e in errors.items() if e is not None}
    if not maes:
        raise InputError(f"decision model of {metric}: no candidate can be cross-validated on "
                         f"its {n} trials; fit with decision = false or add trials")
    best = min(maes, key=lambda k: (maes[k], CANDIDATES.index(k)))
    if best == "polynomial" or errors.get("polynomial") is None:
        return best
    d = np.abs(errors["polynomial"]) - np.abs(errors[best])
    se = float(np.std(d, ddof=1) / math.sqrt(d.size)) if d.size > 1 else math.inf
    return best if float(np.mean(d)) > NOISE_SE * se else "polynomial"


class DecisionSet:
    """The chosen pooled model of every base metric, with its CV+ intervals.

    Build one with :meth:`build` (scores the candidates) or :meth:`from_dict`.

    Parameters
    ----------
    rows : pandas.DataFrame
        Columns ``ho_m, vc_m_s, cav_ns_mm, tau_nm, hold_speed`` and one per
        base metric (NaN where a trial is not fitted on).
    forms : dict
        Base metric -> ``{"hold": ((hO/r, model), ...), "constant": (...)}``.
    chosen : dict
        Base metric -> candidate name.
    ho_levels_m : sequence of float
        The fitted heights (m), kept as the attribute ``ho_levels_m``.
    seed, cv_folds : int
    radius_m : float, default=WHEEL_RADIUS_M
    scores : list of dict, optional
        The cross-validation rows (kept for the tables, not recomputed).
    """

    def __init__(self, rows, *, forms, chosen, ho_levels_m, seed, cv_folds,
                 radius_m=WHEEL_RADIUS_M, scores=()):
        self.rows = rows.reset_index(drop=True)
        self.forms = forms
        self.chosen = dict(chosen)
        self.ho_levels_m = np.asarray(ho_levels_m, float)
        self.seed, self.cv_folds, self.radius_m = int(seed), int(cv_folds), float(radius_m)
        self.scores = [dict(r) for r in scores]
        self.models, self.conformal, self.coverage = {}, {}, {}
        #: Closed-loop factors of the CV+ intervals (:class:`Calibration`), or None.
        self.calibration = None
        self.conformal_levels = {}
        for m, name in self.chosen.items():
            X, y = self.design(m)
            est = candidate(name, m, forms[m], self.seed)
            self.models[m] = est.fit(X, y)
            cp = CVPlus(est, _splits(y.size, self.cv_folds, self.seed)).fit(X, y)
            levels = cp.levels_reachable(CONFORMAL_LEVELS)
            self.conformal_levels[m] = levels
            if not levels:
                continue
            self.conformal[m] = cp
            self.coverage[m] = {}
            for lv in levels:
                lo, hi = cp.predict_interval(X, lv)
                self.coverage[m][f"{lv:g}"] = float(np.mean((y >= lo) & (y <= hi)))

    def design(self, metric: str):
        """``(X, y)`` pooled rows of a base metric (finite responses only)."""
        y = self.rows[metric].to_numpy(float)
        keep = np.isfinite(y)
        return _features(self.rows[keep], self.radius_m), y[keep]

    # --------------------------------------------------------- construction
    @classmethod
    def build(cls, data, fits, *, seed: int = 0, cv_folds: int = 5,
              radius_m: float = WHEEL_RADIUS_M) -> DecisionSet:
        """Score the candidates of every base metric of ``fits`` and fit the chosen.

        Parameters
        ----------
        data : PreparedData
            The dataset the polynomials of ``fits`` were fitted on.
        fits : FitSet
        seed, cv_folds : int
        radius_m : float
            Wheel radius (m), the scale of ``hO``.
        """
        rows = training_rows(data)
        forms, chosen, scores = {}, {}, []
        for m in dict.fromkeys(base_metric(x) for x in fits.metrics):
            forms[m] = {kind: tuple((float(np.round(f.ho_m / radius_m, 6)), f.model)
                                    for f in fits.entries if f.metric == name)
                        for kind, name in (("hold", m), ("constant", m + TAU_SUFFIX))}
            if not forms[m]["constant"]:
                forms[m]["constant"] = "poly111"
            forms[m]["nonnegative"] = m in fits.info.get("settings", {}).get("nonnegative", ())
            y = rows[m].to_numpy(float)
            keep = np.isfinite(y)
            X, y, ho = _features(rows[keep], radius_m), y[keep], rows["ho_m"][keep].to_numpy()
            cv = _splits(y.size, cv_folds, seed)
            errors = {}
            for name in CANDIDATES:
                try:
                    errors[name] = _out_of_fold(candidate(name, m, forms[m], seed), X, y, cv) - y
                except (InputError, ValueError) as exc:
                    logger.warning("%s: candidate %s is not cross-validated (%s)", m, name, exc)
                    errors[name] = None
            chosen[m] = _choose(errors, m, int(y.size))
            for name, e in errors.items():
                for h in (None, *np.unique(ho)):
                    at = np.ones(y.size, bool) if h is None else np.isclose(ho, h)
                    ok = e is not None and np.all(np.isfinite(e[at]))
                    scores.append({
                        "metric": m, "ho_m": None if h is None else float(h),
                        "candidate": name, "n": int(at.sum()),
                        "cv_mae": _num(np.mean(np.abs(e[at]))) if ok else None,
                        "cv_rmse": _num(np.sqrt(np.mean(e[at] ** 2))) if ok else None})
        logger.info("decision models: %s", ", ".join(f"{k}={v}" for k, v in chosen.items()))
        return cls(rows, forms=forms, chosen=chosen, ho_levels_m=fits.ho_levels_m, seed=seed,
                   cv_folds=cv_folds, radius_m=radius_m, scores=scores)

    # ------------------------------------------------------------- queries
    def model_of(self, metric: str) -> str:
        """The candidate chosen for ``metric`` (or its constant-torque twin)."""
        return self.chosen.get(base_metric(metric), "polynomial")

    def features(self, metric: str, ho_m: float, X) -> np.ndarray:
        """Pooled features of the rows of ``X`` (columns of the FitSet's variables)."""
        X = np.asarray(X, float)
        n = X.shape[0]
        tau = X[:, 2] if is_tau_metric(metric) else np.zeros(n)
        hold = np.zeros(n) if is_tau_metric(metric) else np.ones(n)
        h = np.broadcast_to(np.asarray(ho_m, float) / self.radius_m, (n,))
        return np.column_stack([h, X[:, 0], X[:, 1], tau, hold])

    def predict(self, metric: str, ho_m: float, X) -> np.ndarray:
        """The chosen model's prediction of ``metric`` at ``ho_m``."""
        return self.models[base_metric(metric)].predict(self.features(metric, ho_m, X))

    def predict_interval(self, metric: str, ho_m, X, level: float = 0.95):
        """CV+ bounds ``(low, high)`` of the chosen model at a level of CONFORMAL_LEVELS,
        rescaled by the closed-loop ``calibration`` when there is one (``ho_m``: one
        height, or one per row of ``X``)."""
        k = [i for i, lv in enumerate(CONFORMAL_LEVELS) if abs(lv - float(level)) < 1e-12]
        if not k:
            raise InputError(f"conformal intervals are fitted at the levels "
                             f"{', '.join(f'{lv:g}' for lv in CONFORMAL_LEVELS)}; got "
                             f"level = {level!r}; use one of those")
        m = base_metric(metric)
        lv = CONFORMAL_LEVELS[k[0]]
        if lv not in self.conformal_levels.get(m, ()):
            n = int(np.isfinite(self.rows[m].to_numpy(float)).sum())
            raise InputError(f"the conformal interval of {m} at level {lv:g} needs at least "
                             f"{math.ceil(lv / (1 - lv) - 1e-9)} trials, the fits have {n}; "
                             "lower the level or set constraint.interval = 'observation'")
        lo, hi = self.conformal[m].predict_interval(self.features(metric, ho_m, X), lv)
        if self.calibration is None:
            return lo, hi
        return self.calibration.apply(m, lv, ho_m, lo, hi)

    def uncalibrated(self) -> DecisionSet:
        """A view of the same models without the closed-loop calibration."""
        import copy

        view = copy.copy(self)
        view.calibration = None
        return view

    def table(self) -> pd.DataFrame:
        """One row per base metric: chosen model, n, CV MAE and RMSE of each candidate."""
        out = []
        for m, name in self.chosen.items():
            row = {"metric": m, "chosen": name, "n": None}
            for s in self.scores:
                if s["metric"] == m and s["ho_m"] is None:
                    row["n"] = s["n"]
                    row[f"cv_mae_{s['candidate']}"] = s["cv_mae"]
                    row[f"cv_rmse_{s['candidate']}"] = s["cv_rmse"]
            row["coverage_95"] = self.coverage.get(m, {}).get("0.95", math.nan)
            out.append(row)
        return pd.DataFrame(out).astype({c: float for c in out[0] if c.startswith("cv_")}) \
            if out else pd.DataFrame(columns=["metric", "chosen", "n"])

    def level_table(self) -> pd.DataFrame:
        """Out-of-fold MAE and RMSE of every candidate per base metric and height."""
        rows = [s for s in self.scores if s["ho_m"] is not None]
        return pd.DataFrame(rows, columns=["metric", "ho_m", "candidate", "n", "cv_mae",
                                           "cv_rmse"]).astype({"cv_mae": float,
                                                               "cv_rmse": float})

    # --------------------------------------------------------- persistence
    def to_dict(self) -> dict:
        """The payload: settings, selection, scores and training rows (no pickles)."""
        def forms(v):
            return v if isinstance(v, (str, bool)) else [[h, f] for h, f in v]

        return {
            "candidates": list(CANDIDATES), "conformal_levels": list(CONFORMAL_LEVELS),
            "seed": self.seed, "cv_folds": self.cv_folds, "radius_m": self.radius_m,
            "ho_levels_m": [float(h) for h in self.ho_levels_m],
            "chosen": dict(self.chosen),
            "forms": {m: {k: forms(v) for k, v in f.items()} for m, f in self.forms.items()},
            "coverage": self.coverage,
            "scores": self.scores,
            "rows": {c: [_num(v) for v in self.rows[c]] for c in self.rows.columns},
            **({} if self.calibration is None
               else {"calibration": self.calibration.to_dict()}),
        }

    @classmethod
    def from_dict(cls, payload: dict) -> DecisionSet:
        """Refit the chosen models of a :meth:`to_dict` payload."""
        def forms(v):
            if isinstance(v, (str, bool)):
                return v
            return tuple((float(h), str(f)) for h, f in v)

        for m, name in payload["chosen"].items():
            if name not in CANDIDATES:
                raise InputError(f"decision model of {m} is {name!r}, not one of "
                                 f"{', '.join(CANDIDATES)}; refit with 'surrogate fit'")
        rows = pd.DataFrame({c: np.array([np.nan if v is None else v for v in vals], float)
                             for c, vals in payload["rows"].items()})
        out = cls(rows, forms={m: {k: forms(v) for k, v in f.items()}
                               for m, f in payload["forms"].items()},
                  chosen=payload["chosen"], ho_levels_m=payload["ho_levels_m"],
                  seed=payload["seed"], cv_folds=payload["cv_folds"],
                  radius_m=payload["radius_m"], scores=payload.get("scores", ()))
        if payload.get("calibration") is not None:
            out.calibration = Calibration.from_dict(payload["calibration"])
        return out


class DecisionMixin:
    """The decision-model half of :class:`~surrogate.FitSet` (needs ``_decision``)."""

    _decision = None

    @property
    def decision(self):
        """The :class:`DecisionSet`, or None when the fits have none."""
        return self._decision

    @property
    def interval_kinds(self) -> tuple:
        """Kinds :meth:`predict_interval` accepts (``"conformal"`` with a decision set)."""
        return ("observation", "confidence") + (("conformal",) if self._decision else ())

    def _uses_decision(self, metric: str, ho_m: float) -> bool:
        if self._decision is None or self._decision.model_of(metric) == "polynomial":
            return False
        bracket(self._levels, ho_m)
        return True

    def predict_reference(self, metric: str, ho_m: float, X) -> np.ndarray:
        """The paper polynomials' prediction (what :meth:`predict` gives without a
        decision set)."""
        X = self._X(metric, X)
        exps, coef = self.polynomial(metric, ho_m)
        return evaluate_polynomial(exps, coef, X)

    def _conformal_interval(self, metric: str, ho_m: float, X, level: float):
        if self._decision is None:
            raise InputError(f"kind 'conformal' needs decision models; the fits have none "
                             f"(kinds: {', '.join(self.interval_kinds)}); refit with "
                             "decision=True (surrogate fit --decision)")
        bracket(self._levels, ho_m)
        return self._decision.predict_interval(metric, ho_m, X, level)

    def decision_table(self) -> pd.DataFrame:
        """Metric, model chosen, CV MAE/RMSE of each candidate, n (empty without)."""
        if self._decision is None:
            return pd.DataFrame(columns=["metric", "chosen", "n"])
        return self._decision.table()

    def _decision_payload(self) -> dict:
        return {} if self._decision is None else {"decision": self._decision.to_dict()}

    def _load_decision(self, payload: dict) -> None:
        if payload.get("decision") is not None:
            self._decision = DecisionSet.from_dict(payload["decision"])
