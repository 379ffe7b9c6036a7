"""Seeded k-fold cross-validation and brute-force leave-one-out.

Both report a pooled RMSE over every held-out prediction,
``sqrt(sum w e^2 / sum w)``, so that ``cv_rmse`` and ``loo_rmse`` are on the
same scale as ``rmse``. Folds come from
``KFold(n_splits, shuffle=True, random_state=seed)``: the same seed gives the
same folds, and every model compared on a dataset sees the same folds.
A plain least-squares :class:`PolynomialSurface` is cross-validated on its
design matrix directly (same numbers, no refitting overhead).
"""

from __future__ import annotations

import logging

import numpy as np
from sklearn.base import clone
from sklearn.model_selection import KFold

from surrogate.checks import check_seed
from surrogate.errors import InputError
from surrogate.surfaces.estimator import PolynomialSurface
from surrogate.surfaces.lsq import solve_weighted
from surrogate.surfaces.stats import pooled_rmse
from surrogate.surfaces.terms import design_matrix, resolve_terms

__all__ = ["check_folds", "check_seed", "kfold_splits", "kfold_rmse", "loo_rmse_bruteforce"]

logger = logging.getLogger(__name__)


def check_folds(folds) -> int:
    """``folds`` if it is an integer of at least 2, else a one-line InputError."""
    if isinstance(folds, bool) or not isinstance(folds, (int, np.integer)) or folds < 2:
        raise InputError(f"cv_folds must be an integer of at least 2, got {folds!r}; "
                         "use 2 or more folds")
    return int(folds)


def kfold_splits(n: int, folds: int = 5, seed: int = 0):
    """The (train, test) index pairs of a shuffled, seeded k-fold split."""
    check_folds(folds)
    if folds > n:
        raise InputError(f"cv_folds = {folds} is more than the n = {n} points; lower "
                         "cv_folds or add points")
    check_seed(seed)
    return list(KFold(n_splits=folds, shuffle=True, random_state=seed).split(np.arange(n)))


def _is_plain_polynomial(est) -> bool:
    return (
        isinstance(est, PolynomialSurface)
        and est.robust == "off"
        and est.lower is None
        and est.upper is None
        and est.prediction_min is None
        and est.prediction_max is None
    )


def _plain_fold_sse(est, X, y, w, splits):
    terms = resolve_terms(est.model, X.shape[1])
    Z = design_matrix(X, terms.array)
    total = 0.0
    for k, (train, test) in enumerate(splits):
        n_train = int(np.count_nonzero(w[train] > 0))
        if n_train <= terms.n_terms:
            raise InputError(
                f"fold {k + 1} of {len(splits)} trains on n = {n_train} points, not more "
                f"than the {terms.n_terms} terms of {terms.name}; use fewer folds or a "
                f"model with fewer terms"
            )
        sol = solve_weighted(Z[train], y[train], w[train], full=False)
        if sol.rank < terms.n_terms:
            raise InputError(
                f"fold {k + 1} of {len(splits)}: the design of {terms.name} on its "
                f"{n_train} training points is rank-deficient (rank {sol.rank} < "
                f"{terms.n_terms} terms); use fewer folds or a model with fewer terms"
            )
        total += float(np.sum(w[test] * (y[test] - Z[test] @ sol.coef) ** 2))
    return total


def kfold_rmse(estimator, X, y, *, folds: int = 5, seed: int = 0, sample_weight=None,
               splits=None) -> float:
    """Cross-validated RMSE of ``estimator`` on ``(X, y)``.

    Parameters
    ----------
    estimator : regressor
        Any scikit-learn regressor (cloned for every fold).
    X : array-like of shape (n, n_features)
    y : array-like of shape (n,)
    folds : int, default=5
    seed : int, default=0
        Seed of the fold shuffle.
    sample_weight : array-like of shape (n,), optional
        Used in the training folds and to weight held-out errors.
    splits : list of (train, test), optional
        Precomputed folds (overrides ``folds`` and ``seed``).

    Returns
    -------
    float
        ``sqrt(sum w e^2 / sum w)`` over all held-out points.

    Raises
    ------
    InputError
        If a training fold cannot be fitted (for example rank-deficient).

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> X = rng.uniform(size=(30, 2))
    >>> y = 1 + X[:, 0] - 2 * X[:, 1] + 0.01 * rng.normal(size=30)
    >>> round(kfold_rmse(PolynomialSurface("poly11"), X, y, seed=0), 4)
    0.0103
    """
    X = np.asarray(getattr(X, "values", X), dtype=float)
    y = np.asarray(y, dtype=float)
    n = X.shape[0]
    w = np.ones(n) if sample_weight is None else np.asarray(sample_weight, dtype=float)
    if splits is None:
        splits = kfold_splits(n, folds, seed)
    if _is_plain_polynomial(estimator):
        return pooled_rmse(_plain_fold_sse(estimator, X, y, w, splits), w)
    total = 0.0
    for train, test in splits:
        est = clone(estimator)
        if sample_weight is None:
            est.fit(X[train], y[train])
        else:
            est.fit(X[train], y[train], sample_weight=w[train])
        total += float(np.sum(w[test] * (y[test] - est.predict(X[test])) ** 2))
    return pooled_rmse(total, w)


def loo_rmse_bruteforce(estimator, X, y, sample_weight=None) -> float:
    """Leave-one-out RMSE by ``n`` refits (reference for the closed form)."""
    X = np.asarray(getattr(X, "values", X), dtype=float)
    y = np.asarray(y, dtype=float)
    n = X.shape[0]
    w = np.ones(n) if sample_weight is None else np.asarray(sample_weight, dtype=float)
    total = 0.0
    for i in range(n):
        if w[i] <= 0:
            continue
        keep = np.arange(n) != i
        est = clone(estimator)
        est.fit(X[keep], y[keep], sample_weight=w[keep])
        total += w[i] * float((y[i] - est.predict(X[i : i + 1])[0]) ** 2)
    return pooled_rmse(total, w)
