"""CV+ prediction intervals (jackknife+ after k-fold), computed at the one level asked.

Barber, Candès, Ramdas and Tibshirani (2021), "Predictive inference with the
jackknife+", Ann. Statist. 49(1), section 3.4. With ``K`` folds, the model
``mu_k`` fitted without fold ``k`` and the out-of-fold residuals
``R_i = |y_i - mu_{k(i)}(x_i)|``, the interval at a new ``x`` and level
``1 - a`` is::

    low  = the m-th largest  of  mu_{k(i)}(x) - R_i   (i = 1..n)
    high = the m-th smallest of  mu_{k(i)}(x) + R_i,  m = ceil((1 - a)(n + 1))

— MAPIE's ``CrossConformalRegressor(method="plus")`` with absolute
conformity scores, which the tests check it against bit for bit. MAPIE
computes every level it was fitted at with ``nanquantile`` over an
``(n_points, n_trials)`` array on each call; the optimiser asks for one level
at a thousand points per cell of the table, four hundred cells over, so this
takes the order statistic of the one level with :func:`numpy.partition`
(about forty times faster on the paper study's data).
"""

from __future__ import annotations

import math

import numpy as np
from sklearn.base import clone

from surrogate.errors import InputError

__all__ = ["CVPlus", "cv_plus_rank"]


def cv_plus_rank(n: int, level: float) -> int:
    """``ceil(level (n + 1))``: the order statistic of a CV+ bound (> n: none exists).

    Examples
    --------
    >>> cv_plus_rank(380, 0.95), cv_plus_rank(19, 0.95), cv_plus_rank(18, 0.95)
    (362, 19, 19)
    """
    return math.ceil(float(level) * (n + 1) - 1e-9)


class CVPlus:
    """CV+ intervals of a regressor over given folds.

    Parameters
    ----------
    estimator : scikit-learn regressor
        Cloned for every fold.
    cv : scikit-learn splitter or sequence of (train, test) index arrays
        The folds (every trial in exactly one test fold).
    """

    def __init__(self, estimator, cv):
        self.estimator = estimator
        self.cv = cv

    def fit(self, X, y) -> CVPlus:
        """Fit the fold models and keep the out-of-fold residuals."""
        X, y = np.asarray(X, float), np.asarray(y, float)
        splits = self.cv.split(X) if hasattr(self.cv, "split") else self.cv
        self.models_, self.fold_of_ = [], np.full(y.size, -1)
        self.residuals_ = np.full(y.size, np.nan)
        for k, (train, test) in enumerate(splits):
            model = clone(self.estimator).fit(X[train], y[train])
            self.models_.append(model)
            self.fold_of_[test] = k
            self.residuals_[test] = np.abs(y[test] - model.predict(X[test]))
        if np.any(self.fold_of_ < 0):
            raise InputError("CV+ needs every trial in one test fold; the splits leave "
                             f"{int((self.fold_of_ < 0).sum())} out; pass a k-fold split")
        return self

    def levels_reachable(self, levels) -> tuple:
        """The levels whose bounds exist with this many trials (rank <= n)."""
        n = self.residuals_.size
        return tuple(lv for lv in levels if cv_plus_rank(n, lv) <= n)

    def predict_interval(self, X, level: float):
        """``(low, high)`` at ``level`` for the rows of ``X``."""
        n = self.residuals_.size
        m = cv_plus_rank(n, level)
        if m > n:
            raise InputError(f"a CV+ interval at level {level:g} needs at least "
                             f"{math.ceil(level / (1 - level) - 1e-9)} trials, got {n}; lower the "
                             "level or add trials")
        X = np.asarray(X, float)
        mu = np.stack([model.predict(X) for model in self.models_], axis=1)[:, self.fold_of_]
        up = mu + self.residuals_[None, :]
        down = mu - self.residuals_[None, :]
        high = np.partition(up, m - 1, axis=1)[:, m - 1]
        low = np.partition(down, n - m, axis=1)[:, n - m]
        return low, high
