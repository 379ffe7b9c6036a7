"""Model selection by cross-validated RMSE.

For one metric at one height, every candidate term set (``poly11`` ...
``poly33`` by default; for the torque-aware pitch rate three-variable sets)
and optionally a Gaussian process are scored by :func:`kfold_rmse` on the
same folds. The best is the lowest CV RMSE; a tie (within a relative
``1e-9``) goes to the model with fewer terms. A candidate that cannot be
fitted on some training fold (too few points, rank-deficient) scores NaN
and is never chosen.
"""

from __future__ import annotations

import logging
import math
import warnings

import numpy as np
from sklearn.exceptions import ConvergenceWarning
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel
from sklearn.pipeline import Pipeline
from sklearn.preprocessing import StandardScaler

from surrogate.errors import InputError
from surrogate.surfaces.crossval import kfold_rmse, kfold_splits
from surrogate.surfaces.estimator import PolynomialSurface
from surrogate.surfaces.terms import CANDIDATE_MODELS, poly_terms

__all__ = [
    "selection_rows",
    "CANDIDATE_MODELS",
    "TAU_CANDIDATE_MODELS",
    "GP_NAME",
    "gaussian_process",
    "compare_models",
    "best_model",
]

logger = logging.getLogger(__name__)

#: Candidates for the torque-aware pitch rate (vc, c_AV, tau).
TAU_CANDIDATE_MODELS = ("poly111", "poly211", "poly221", "poly311", "poly321", "poly331")

#: Name of the Gaussian-process candidate in the scores.
GP_NAME = "gp"


def gaussian_process(seed: int = 0, n_features: int = 2) -> Pipeline:
    """A GP regressor: standardised inputs, anisotropic RBF plus white noise."""
    kernel = ConstantKernel(1.0, (1e-3, 1e6)) * RBF(
        length_scale=np.ones(n_features), length_scale_bounds=(1e-2, 1e4)
    ) + WhiteKernel(1e-2, (1e-12, 1e1))
    return Pipeline([
        ("scale", StandardScaler()),
        ("gp", GaussianProcessRegressor(kernel=kernel, normalize_y=True, random_state=seed)),
    ])


def compare_models(X, y, candidates=CANDIDATE_MODELS, *, folds: int = 5, seed: int = 0,
                   sample_weight=None, gp: bool = False, splits=None) -> dict:
    """CV RMSE of each candidate on ``(X, y)``, all on the same folds.

    Parameters
    ----------
    X : array-like of shape (n, n_vars)
    y : array-like of shape (n,)
    candidates : sequence of str, default=CANDIDATE_MODELS
        Model names.
    folds : int, default=5
    seed : int, default=0
        Seed of the folds and of the GP.
    sample_weight : array-like of shape (n,), optional
        Observation weights (not used by the GP).
    gp : bool, default=False
        Also score a Gaussian process (:func:`gaussian_process`) as ``"gp"``.
    splits : list of (train, test), optional
        Precomputed folds (override ``folds`` and ``seed``).

    Returns
    -------
    dict
        Model name -> CV RMSE (NaN when a training fold cannot be fitted).

    Examples
    --------
    >>> from surrogate import compare_models
    >>> from surrogate.surfaces.synthetic import synthetic_dataset
    >>> df = synthetic_dataset(noise=0.5)
    >>> one = df[df.ho_m == df.ho_m.min()]
    >>> scores = compare_models(one[["vc_m_s", "cav_ns_mm"]], one.delta_ec_j)
    >>> min(scores, key=scores.get) in scores
    True
    """
    X = np.asarray(getattr(X, "values", X), dtype=float)
    y = np.asarray(y, dtype=float)
    if splits is None:
        splits = kfold_splits(X.shape[0], folds, seed)
    scores = {}
    for name in candidates:
        try:
            scores[name] = kfold_rmse(
                PolynomialSurface(name), X, y, sample_weight=sample_weight, splits=splits
            )
        except InputError as exc:
            logger.info("model selection: %s scores NaN (%s)", name, exc)
            scores[name] = float("nan")
    if gp:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", ConvergenceWarning)
            scores[GP_NAME] = kfold_rmse(gaussian_process(seed, X.shape[1]), X, y,
                                         splits=splits)
        for w in caught:
            logger.debug("model selection: gp: %s", w.message)
    return scores


def _n_terms(name: str) -> int:
    return 10**9 if name == GP_NAME else poly_terms(name).n_terms


def best_model(scores: dict) -> str | None:
    """Lowest CV RMSE; ties go to fewer terms; None if every score is NaN."""
    finite = {k: v for k, v in scores.items() if v is not None and math.isfinite(v)}
    if not finite:
        return None
    low = min(finite.values())
    tied = [k for k, v in finite.items() if v <= low * (1 + 1e-9)]
    return min(tied, key=lambda k: (_n_terms(k), finite[k]))


_KEEP = ("metric", "ho_m", "model", "best", "best_cv_rmse", "reference", "reference_cv_rmse",
         "reference_is_best")


def selection_rows(table) -> list:
    """The FITS.json rows of a ``FitSet.selection_table()`` (JSON types, NaN as null)."""
    rows = []
    for row in table.to_dict(orient="records"):
        out = {}
        for k in _KEEP:
            v = row[k]
            if isinstance(v, (bool, np.bool_)):
                out[k] = bool(v)
            elif isinstance(v, (float, np.floating)):
                out[k] = float(v) if math.isfinite(float(v)) else None
            else:
                out[k] = v
        rows.append(out)
    return rows
