"""The fitted surfaces of a dataset: every metric at every obstacle height.

:class:`FitSet` is what ``surrogate fit`` writes to FITS.json and what the
optimiser and the table export read. It answers, for any metric and any
``hO`` inside the fitted range, with a polynomial in original units (see
:mod:`surrogate.surfaces.between` for heights between the DoE levels).
"""

from __future__ import annotations

import logging
import math

import numpy as np
import pandas as pd

from surrogate.checks import check_fit_contract, check_surface_fit
from surrogate.errors import InputError
from surrogate.surfaces import io as fits_io
from surrogate.surfaces._checks import check_finite
from surrogate.surfaces.between import (
    SCHEME,
    bracket,
    interpolate_coefficients,
    leave_one_height_out,
)
from surrogate.surfaces.crossval import check_folds, check_seed
from surrogate.surfaces.dataset import (
    METRICS,
    OPTIONAL_METRICS,
    REFERENCE_MODELS,
    TAU_METRIC,
    TAU_VARIABLES,
    VARIABLES,
    fit_levels,
    is_tau_metric,
    prepare_dataset,
    tau_metric,
)
from surrogate.surfaces.decision import DecisionMixin, DecisionSet, check_decision_flag
from surrogate.surfaces.record import SurfaceFit
from surrogate.surfaces.selection import best_model, selection_rows
from surrogate.surfaces.terms import TermSet

__all__ = ["FitSet"]

logger = logging.getLogger(__name__)
PITCH_BASE = "pitch_rate_t2_rad_s"

_METRIC_ORDER = (*METRICS, *OPTIONAL_METRICS, TAU_METRIC,
                 *(tau_metric(m) for m in (*METRICS, *OPTIONAL_METRICS) if m != PITCH_BASE))


def _num(x):
    x = float(x)
    return x if math.isfinite(x) else None


class FitSet(DecisionMixin):
    """Response surfaces of every metric at every fitted obstacle height.

    Build one with :meth:`fit_dataset` or :meth:`from_json`.

    Parameters
    ----------
    fits : sequence of SurfaceFit
    dxw_limit_m : float
        The constraint limit ``8/3 dL`` of the data.
    design_box : dict
        Variable -> (low, high) of the fitted trials.
    has_torque_factor : bool
    info : dict, optional
        Provenance: source counts, settings and between-heights validation.

    Examples
    --------
    >>> from surrogate.surfaces.synthetic import synthetic_dataset
    >>> fs = FitSet.fit_dataset(synthetic_dataset(), seed=0, cv_folds=5)
    >>> fs.metrics
    ('delta_ec_j', 'pitch_rate_t2_rad_s', 'cdwo_s', 'dxw_max_m')
    >>> fs.entry("delta_ec_j", fs.ho_levels_m[0]).names
    ('e00', 'e10', 'e01', 'e20', 'e11')
    >>> exps, coef = fs.polynomial("cdwo_s", 0.05)   # between two DoE levels
    >>> exps.shape[1], coef.shape == (exps.shape[0],)
    (2, True)
    >>> fs.predict("delta_ec_j", 0.05, [[9.0, 1.6]]).shape
    (1,)
    """

    def __init__(self, fits, *, dxw_limit_m, design_box, has_torque_factor, info=None,
                 outcomes=()):
        self._outcomes = {(o.outcome, o.policy, float(o.ho_m)): o for o in outcomes}
        self._fits = {}
        for f in fits:
            self._fits[(f.metric, float(f.ho_m))] = f
        present = {m for m, _ in self._fits}
        self._metrics = tuple(m for m in _METRIC_ORDER if m in present)
        self._levels = np.array(sorted({h for _, h in self._fits}), dtype=float)
        for m in self._metrics:
            have = sorted(h for mm, h in self._fits if mm == m)
            if not np.array_equal(np.array(have), self._levels):
                raise InputError(
                    f"metric {m} is fitted at {len(have)} of the {self._levels.size} heights; "
                    f"every metric needs a fit at every height"
                )
        self._dxw_limit_m = float(dxw_limit_m)
        self._design_box = {str(k): (float(v[0]), float(v[1])) for k, v in design_box.items()}
        self._has_torque = bool(has_torque_factor)
        self.info = dict(info or {})

    # --------------------------------------------------------- construction
    @classmethod
    def fit_dataset(cls, df: pd.DataFrame, *, seed: int = 0, cv_folds: int = 5, models=None,
                    metrics=METRICS, normalize: bool = True, robust: str = "off",
                    nonnegative=(), select: bool = True, gp: bool = False,
                    decision: bool = False) -> FitSet:
        """Fit every metric at every obstacle height of a dataset.

        Parameters
        ----------
        df : pandas.DataFrame
            One row per trial (columns of ``surrogate.sim.columns``).
        seed : int, default=0
            Seed of the cross-validation folds (and of the GP).
        cv_folds : int, default=5
            Folds of the k-fold cross-validation.
        models : dict, optional
            Metric -> model name overriding the defaults (``"cv"``: best
            cross-validated candidate).
        metrics : sequence of str, default=METRICS
            Metrics to fit (the torque-aware pitch rate is added when the
            data has a torque factor).
        normalize : bool, default=True
            Solve in centred and scaled variables (results in original units
            are the same; the numerics are better conditioned).
        robust : {"off", "bisquare"}, default="off"
        nonnegative : sequence of str, default=()
            Metrics whose prediction is constrained to be >= 0 over the
            design box of each height (QP fit).
        select : bool, default=True
            Score the candidate models of every metric and height.
        gp : bool, default=False
            Include a Gaussian process among the scored candidates.
        decision : bool, default=False
            Also fit the decision models (:class:`~surrogate.DecisionSet`).

        Returns
        -------
        FitSet
        """
        check_seed(seed)
        check_folds(cv_folds)
        check_decision_flag(decision)
        data = prepare_dataset(df, metrics)
        fits, frames = fit_levels(
            data, seed=seed, cv_folds=cv_folds, models=models, normalize=normalize,
            robust=robust, nonnegative=nonnegative, select=select, gp=gp,
        )
        box = data.design_box()
        info = {
            "level_boxes": data.level_boxes(),
            "source": data.source_info(),
            "settings": {
                "seed": int(seed),
                "cv_folds": int(cv_folds),
                "normalize": bool(normalize),
                "robust": robust,
                "nonnegative": sorted(nonnegative),
                "models": {k: v for k, v in sorted((models or {}).items())},
                "gp": bool(gp),
            },
        }
        from surrogate.surfaces.outcomes import fit_outcomes

        outcomes = fit_outcomes(df, seed=seed, cv_folds=cv_folds, decimals=9)
        fs = cls(fits, dxw_limit_m=data.dxw_limit_m, design_box=box,
                 has_torque_factor=data.has_torque_factor, info=info, outcomes=outcomes)
        loho = leave_one_height_out(fs, frames)
        fs.info["between_heights"] = {
            "scheme": SCHEME,
            "loho": [
                {k: (_num(v) if isinstance(v, float) else v) for k, v in row.items()}
                for row in loho.to_dict(orient="records")
            ],
        }
        if decision:
            fs._decision = DecisionSet.build(data, fs, seed=seed, cv_folds=cv_folds)
        logger.info("fitted %d surfaces at %d heights (%d trials excluded)",
                    len(fits), fs.ho_levels_m.size, info["source"]["n_excluded"])
        return fs

    # ------------------------------------------------------------ contract
    @property
    def metrics(self) -> tuple:
        """Metric names present, in a fixed order."""
        return self._metrics

    @property
    def ho_levels_m(self) -> np.ndarray:
        """Sorted fitted obstacle heights (m)."""
        return self._levels.copy()

    @property
    def dxw_limit_m(self) -> float:
        """The constraint limit ``8/3 dL`` (m) of the data."""
        return self._dxw_limit_m

    @property
    def has_torque_factor(self) -> bool:
        """Whether the data varied a constant wheel torque."""
        return self._has_torque

    @property
    def design_box(self) -> dict:
        """Variable name -> (low, high) of the fitted trials."""
        return dict(self._design_box)

    def data_box_at(self, ho_m: float) -> dict:
        """Variable -> (low, high) of the crossing trials at ``ho_m``.

        At a fitted height, the range of its own trials; between two heights,
        the intersection of theirs (a surface between them is only supported
        where both are). Empty when the fits do not record it.
        """
        boxes = self.info.get("level_boxes") if isinstance(self.info, dict) else None
        if not boxes:
            return {}
        levels = np.array([b["ho_m"] for b in boxes])
        exact = [b for b in boxes if abs(b["ho_m"] - ho_m) <= 1e-12]
        i = int(np.clip(np.searchsorted(levels, ho_m), 1, len(boxes) - 1))
        use = exact or boxes[max(i - 1, 0):i + 1]
        return {v: (max(b[v][0] for b in use), min(b[v][1] for b in use)) for v in VARIABLES}

    @property
    def entries(self) -> tuple:
        """Every :class:`SurfaceFit`, by metric then height."""
        return tuple(self._fits[(m, float(h))] for m in self._metrics for h in self._levels)

    def _check_metric(self, metric):
        if metric not in self._metrics:
            raise InputError(
                f"metric {metric!r} is not fitted; available: {', '.join(self._metrics)}"
            )

    def variables(self, metric: str) -> tuple:
        """Input variables of ``metric``, in the order of the exponent columns."""
        self._check_metric(metric)
        return TAU_VARIABLES if is_tau_metric(metric) else VARIABLES

    def entry(self, metric: str, ho_m: float) -> SurfaceFit:
        """The fit of ``metric`` at a fitted height (InputError otherwise)."""
        self._check_metric(metric)
        a, b, _ = bracket(self._levels, ho_m)
        if a != b:
            raise InputError(
                f"ho_m = {float(ho_m):g} m is not a fitted height "
                f"({', '.join(f'{h:g}' for h in self._levels)}); use polynomial() or "
                f"predict(), which interpolate between heights"
            )
        return self._fits[(metric, float(self._levels[a]))]

    def polynomial(self, metric: str, ho_m: float):
        """``(exponents, coef)`` of ``metric`` at ``ho_m`` in original units.

        ``prediction = sum_k coef[k] * prod_v x_v ** exponents[k, v]`` with
        ``x`` in the order of :meth:`variables`. Between two fitted heights
        the coefficients are interpolated linearly in ``hO`` on the union of
        the two term sets.
        """
        self._check_metric(metric)
        a, b, lam = bracket(self._levels, ho_m)
        fa = self._fits[(metric, float(self._levels[a]))]
        if a == b:
            return np.array(fa.exponents, dtype=int), np.array(fa.coefficients, dtype=float)
        fb = self._fits[(metric, float(self._levels[b]))]
        ta = TermSet(fa.model, tuple(map(tuple, fa.exponents)), fa.names)
        tb = TermSet(fb.model, tuple(map(tuple, fb.exponents)), fb.names)
        union, coef = interpolate_coefficients(ta, fa.coefficients, tb, fb.coefficients, lam)
        return union.array, coef

    def _X(self, metric, X):
        X = np.atleast_2d(np.asarray(X, dtype=float))
        names = self.variables(metric)
        if X.ndim != 2 or X.shape[1] != len(names):
            raise InputError(
                f"X for {metric} must have shape (n, {len(names)}) with columns "
                f"{', '.join(names)}; got shape {X.shape}"
            )
        check_finite(X, "X", names)
        return X

    def predict(self, metric: str, ho_m: float, X) -> np.ndarray:
        """Predict ``metric`` at height ``ho_m`` for the rows of ``X``.

        Parameters
        ----------
        metric : str
        ho_m : float
            Inside ``[min, max]`` of :attr:`ho_levels_m`.
        X : array-like of shape (n, n_vars)
            Columns as :meth:`variables`.

        Returns
        -------
        ndarray of shape (n,)
            The decision model's when the fits have one that beat the
            polynomials (:meth:`predict_reference` is the polynomials').
        """
        X = self._X(metric, X)
        if self._uses_decision(metric, ho_m):
            return self._decision.predict(metric, ho_m, X)
        return self.predict_reference(metric, ho_m, X)

    def predict_interval(self, metric: str, ho_m: float, X, level: float = 0.95,
                         kind: str = "observation"):
        """Prediction bounds of ``metric`` at ``ho_m`` (MATLAB ``predint``).

        Between two fitted heights the bounds of the two fits are
        interpolated linearly (see :mod:`surrogate.surfaces.between`).
        ``kind="conformal"``: the decision model's CV+ bounds (see
        :attr:`interval_kinds`).

        Returns
        -------
        low, high : ndarray of shape (n,)
        """
        X = self._X(metric, X)
        if kind == "conformal":
            return self._conformal_interval(metric, ho_m, X, level)
        a, b, lam = bracket(self._levels, ho_m)
        lo_a, hi_a = self._fits[(metric, float(self._levels[a]))].predict_interval(X, level, kind)
        if a == b:
            return lo_a, hi_a
        lo_b, hi_b = self._fits[(metric, float(self._levels[b]))].predict_interval(X, level, kind)
        return (1 - lam) * lo_a + lam * lo_b, (1 - lam) * hi_a + lam * hi_b

    # ------------------------------------------------------------- outcomes
    @property
    def outcomes(self) -> tuple:
        """The outcome classifiers (:class:`~surrogate.surfaces.outcomes.OutcomeModel`)."""
        return tuple(self._outcomes[k] for k in sorted(self._outcomes))

    def has_outcome(self, outcome: str, policy: str) -> bool:
        """Whether ``P(outcome)`` of ``policy`` is fitted at every height."""
        return all((outcome, policy, float(h)) in self._outcomes for h in self._levels)

    def probability(self, outcome: str, policy: str, ho_m: float, X) -> np.ndarray:
        """``P(outcome)`` of ``policy`` at ``ho_m`` for the rows of ``X``.

        Between two fitted heights the probabilities of the two are
        interpolated linearly in ``hO``.
        """
        if not self.has_outcome(outcome, policy):
            raise InputError(f"fits have no classifier of {outcome!r} for the {policy} "
                             "policy at every height; refit with 'surrogate fit' on data "
                             "with that policy")
        a, b, lam = bracket(self._levels, ho_m)
        pa = self._outcomes[(outcome, policy, float(self._levels[a]))].predict_proba(X)
        if a == b:
            return pa
        pb = self._outcomes[(outcome, policy, float(self._levels[b]))].predict_proba(X)
        return (1 - lam) * pa + lam * pb

    def outcome_table(self) -> pd.DataFrame:
        """One row per outcome classifier: kind, counts, CV log-loss and Brier score."""
        cols = ["outcome", "policy", "ho_m", "kind", "n", "n_positive", "cv_folds",
                "cv_log_loss", "cv_brier"]
        return pd.DataFrame([{c: getattr(o, c) for c in cols} for o in self.outcomes],
                            columns=cols)

    # --------------------------------------------------------------- tables
    def table(self) -> pd.DataFrame:
        """One row per fit: metric, height, model, n, statistics."""
        rows = []
        for f in self.entries:
            rows.append({
                "metric": f.metric, "ho_m": f.ho_m, "model": f.model, "n": f.n,
                "n_excluded": f.n_excluded, "sse": f.sse, "rsquare": f.rsquare, "dfe": f.dfe,
                "adjrsquare": f.adjrsquare, "rmse": f.rmse, "cv_rmse": f.cv_rmse,
                "loo_rmse": f.loo_rmse, "q2": f.q2,
            })
        return pd.DataFrame(rows)

    def coefficient_table(self) -> pd.DataFrame:
        """One row per coefficient: metric, height, name, value, 95 % bounds."""
        rows = []
        for f in self.entries:
            for name, b, lo, hi in zip(f.names, f.coefficients, f.ci95_low, f.ci95_high,
                                       strict=True):
                rows.append({"metric": f.metric, "ho_m": f.ho_m, "name": name,
                             "coefficient": b, "ci95_low": lo, "ci95_high": hi})
        return pd.DataFrame(rows)

    def selection_table(self) -> pd.DataFrame:
        """Model selection: CV RMSE of every candidate and the verdict.

        Columns ``metric, ho_m, model`` (fitted), ``best``, ``best_cv_rmse``,
        ``reference`` (the paper's form), ``reference_cv_rmse``,
        ``reference_is_best`` and one column per candidate.
        """
        rows = []
        for f in self.entries:
            if not f.selection:
                continue
            best = best_model(f.selection)
            ref = REFERENCE_MODELS.get(f.metric)
            row = {
                "metric": f.metric, "ho_m": f.ho_m, "model": f.model, "best": best,
                "best_cv_rmse": f.selection.get(best, float("nan")) if best else float("nan"),
                "reference": ref,
                "reference_cv_rmse": f.selection.get(ref, float("nan")) if ref else float("nan"),
                "reference_is_best": (best == ref) if ref else None,
            }
            row.update(f.selection)
            rows.append(row)
        return pd.DataFrame(rows)

    def between_heights_table(self) -> pd.DataFrame:
        """Leave-one-height-out validation of the between-heights scheme."""
        rows = self.info.get("between_heights", {}).get("loho", [])
        df = pd.DataFrame(rows, columns=["metric", "ho_m", "n", "rmse", "fit_rmse"])
        return df.astype({"rmse": float, "fit_rmse": float})

    # --------------------------------------------------------- persistence
    def to_dict(self) -> dict:
        """The FITS.json payload."""
        return {
            "format": fits_io.FORMAT,
            "version": fits_io.FORMAT_VERSION,
            "metrics": list(self._metrics),
            "variables": {m: list(self.variables(m)) for m in self._metrics},
            "ho_levels_m": [float(h) for h in self._levels],
            "dxw_limit_m": self._dxw_limit_m,
            "has_torque_factor": self._has_torque,
            "design_box": {k: [lo, hi] for k, (lo, hi) in sorted(self._design_box.items())},
            "between_heights_scheme": SCHEME,
            "info": self.info,
            "selection": {"rows": self._selection_rows()},
            "fits": [f.to_dict() for f in self.entries],
            "outcomes": [o.to_dict() for o in self.outcomes],
            **self._decision_payload(),
        }

    def _selection_rows(self) -> list:
        return selection_rows(self.selection_table())

    @classmethod
    def from_dict(cls, payload: dict) -> FitSet:
        """Inverse of :meth:`to_dict`."""
        from surrogate.surfaces.outcomes import OutcomeModel

        try:
            fits = [SurfaceFit.from_dict(d) for d in payload["fits"]]
            for f in fits:
                check_surface_fit(f)
            outcomes = [OutcomeModel.from_dict(d) for d in payload.get("outcomes", [])]
            fs = cls(
                fits,
                dxw_limit_m=payload["dxw_limit_m"],
                design_box={k: tuple(v) for k, v in payload["design_box"].items()},
                has_torque_factor=payload["has_torque_factor"],
                info=payload.get("info", {}),
                outcomes=outcomes,
            )
            fs._load_decision(payload)
            check_fit_contract(fs)
            return fs
        except (KeyError, TypeError, ValueError, AttributeError, IndexError, OverflowError,
                MemoryError) as exc:
            if isinstance(exc, InputError):
                raise
            raise InputError(
                f"fits payload is malformed ({type(exc).__name__}: {exc}); refit with "
                f"`surrogate fit`"
            ) from None

    def to_json(self, path) -> None:
        """Write FITS.json atomically (portable JSON, no pickle)."""
        fits_io.write_payload(path, self.to_dict())

    @classmethod
    def from_json(cls, path) -> FitSet:
        """Read a FITS.json written by :meth:`to_json`."""
        return cls.from_dict(fits_io.read_payload(path))

    def digest(self) -> str:
        """SHA-256 hex of the canonical JSON payload (provenance)."""
        return fits_io.digest(self.to_dict())

    def __repr__(self) -> str:
        return (
            f"FitSet(metrics={self._metrics}, ho_levels_m={np.round(self._levels, 6).tolist()}, "
            f"has_torque_factor={self._has_torque})"
        )
