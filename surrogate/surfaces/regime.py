"""Pooled estimators of a crossing metric over every obstacle height.

Every estimator here reads the pooled feature matrix of
:data:`FEATURES` — ``hO`` over the wheel radius, ``vc``, ``c_AV``, the
constant wheel torque (0 for a hold-speed trial) and the hold-speed flag —
so that one model serves a metric and its constant-torque twin, and
``hO`` is a variable rather than a level.

* :class:`PooledPolynomial` is the paper's surfaces behind that matrix: one
  polynomial per height and policy (hold-speed rows in ``(vc, c_AV)``,
  constant-torque rows in ``(vc, c_AV, tau)``), predictions interpolated
  linearly in ``hO`` between the heights, as :class:`~surrogate.FitSet` does
  (linear in the coefficients is linear in the prediction).
* :func:`flexible_model` is a small extremely randomised forest.
* :class:`RegimeRegressor` is a calibrated classifier of the regime
  (``y`` above ``threshold``) with a forest per regime.
"""

from __future__ import annotations

from numbers import Integral, Real

import numpy as np
from sklearn.base import BaseEstimator, RegressorMixin, _fit_context
from sklearn.calibration import CalibratedClassifierCV
from sklearn.ensemble import ExtraTreesClassifier, ExtraTreesRegressor
from sklearn.utils._param_validation import Interval, StrOptions
from sklearn.utils.validation import check_is_fitted, validate_data

from surrogate.surfaces.estimator import PolynomialSurface

__all__ = ["FEATURES", "CREEP_S", "N_TREES", "PooledPolynomial", "RegimeRegressor",
           "flexible_model", "two_means_threshold"]

#: Columns of the pooled feature matrix.
FEATURES = ("ho_over_radius", "vc_m_s", "cav_ns_mm", "tau_nm", "hold_speed")
#: A wheel-obstacle contact longer than this (s) is a creep up the face, not a roll over the
#: edge (the CDWO regimes).
CREEP_S = 0.05
#: Trees of every forest: ~9 ms to predict 1000 points on one core (few trees keep the
#: optimiser's grid searches fast).
N_TREES = 40
_DECIMALS = 6


def flexible_model(seed: int = 0) -> ExtraTreesRegressor:
    """The pooled flexible candidate: an extremely randomised forest (one core)."""
    return ExtraTreesRegressor(n_estimators=N_TREES, min_samples_leaf=2, random_state=seed,
                               n_jobs=1)


def two_means_threshold(y) -> float:
    """The split of ``y`` into two groups with the least within-group sum of squares.

    Examples
    --------
    >>> two_means_threshold([0.0, 0.1, 0.2, 5.0, 5.1])
    2.6
    """
    v = np.sort(np.asarray(y, dtype=float))
    n = v.size
    if n < 2 or v[0] == v[-1]:
        return float(v[-1]) if n else 0.0
    c1, c2 = np.cumsum(v), np.cumsum(v**2)
    k = np.arange(1, n)
    left = c2[:-1] - c1[:-1] ** 2 / k
    right = (c2[-1] - c2[:-1]) - (c1[-1] - c1[:-1]) ** 2 / (n - k)
    i = int(np.argmin(left + right))
    return float((v[i] + v[i + 1]) / 2)


def _forms(value, level):
    if isinstance(value, str):
        return value
    return dict(value).get(level, dict(value)[min(dict(value), key=lambda h: abs(h - level))])


class PooledPolynomial(RegressorMixin, BaseEstimator):
    """The per-height polynomials of one metric behind the pooled feature matrix.

    Parameters
    ----------
    hold_model : str or tuple of (float, str), default="poly22"
        Polynomial form of the hold-speed rows ``(vc, c_AV)``: one name, or
        ``(hO / radius, name)`` pairs per height (the nearest is used).
    constant_model : str or tuple of (float, str), default="poly321"
        Form of the constant-torque rows ``(vc, c_AV, tau)``.
    normalize : bool, default=True
    nonnegative : bool, default=False
        Constrain the hold-speed polynomials to be >= 0 over their data box
        (the fit's ``nonnegative`` option, which constrains two-variable
        models only).

    Attributes
    ----------
    surfaces_ : dict
        ``hold flag -> (levels, fitted PolynomialSurface per level)``.

    Examples
    --------
    >>> import numpy as np
    >>> rng = np.random.default_rng(0)
    >>> X = np.column_stack([np.repeat([0.2, 0.4], 40), rng.uniform(5, 10, 80),
    ...                      rng.uniform(1, 2, 80), np.zeros(80), np.ones(80)])
    >>> y = X[:, 0] * X[:, 1] + X[:, 2]
    >>> m = PooledPolynomial(hold_model="poly11").fit(X, y)
    >>> round(float(m.predict([[0.3, 8.0, 1.5, 0.0, 1.0]])[0]), 9)
    3.9
    """

    _parameter_constraints: dict = {
        "hold_model": [str, tuple],
        "constant_model": [str, tuple],
        "normalize": ["boolean"],
        "nonnegative": ["boolean"],
    }

    def __init__(self, hold_model="poly22", constant_model="poly321", *, normalize=True,
                 nonnegative=False):
        self.hold_model = hold_model
        self.constant_model = constant_model
        self.normalize = normalize
        self.nonnegative = nonnegative

    @_fit_context(prefer_skip_nested_validation=True)
    def fit(self, X, y):
        """Fit one polynomial per height and policy present in ``X``."""
        X, y = validate_data(self, X, y, y_numeric=True)
        self.surfaces_ = {}
        heights = np.round(X[:, 0], _DECIMALS)
        for flag, cols, form in ((1.0, [1, 2], self.hold_model),
                                 (0.0, [1, 2, 3], self.constant_model)):
            rows = X[:, 4] == flag
            levels = np.unique(heights[rows])
            fits = []
            for h in levels:
                at = rows & (heights == h)
                floor = 0.0 if self.nonnegative and flag == 1.0 else None
                est = PolynomialSurface(_forms(form, float(h)), normalize=self.normalize,
                                        prediction_min=floor)
                fits.append(est.fit(X[at][:, cols], y[at]))
            if levels.size:
                self.surfaces_[flag] = (levels, fits, cols)
        return self

    def predict(self, X):
        """Per-height predictions, linear in ``hO`` between the heights (clamped outside)."""
        check_is_fitted(self)
        X = validate_data(self, X, reset=False)
        out = np.full(X.shape[0], np.nan)
        for flag, (levels, fits, cols) in self.surfaces_.items():
            rows = np.flatnonzero(X[:, 4] == flag)
            if not rows.size:
                continue
            pred = np.column_stack([f.predict(X[rows][:, cols]) for f in fits])
            if levels.size == 1:
                out[rows] = pred[:, 0]
                continue
            h = np.clip(X[rows, 0], levels[0], levels[-1])
            b = np.clip(np.searchsorted(levels, h), 1, levels.size - 1)
            a = b - 1
            lam = (h - levels[a]) / (levels[b] - levels[a])
            i = np.arange(rows.size)
            out[rows] = (1 - lam) * pred[i, a] + lam * pred[i, b]
        return out


class RegimeRegressor(RegressorMixin, BaseEstimator):
    """A classifier of the regime (``y > threshold``) and a forest per regime.

    Parameters
    ----------
    threshold : float or None, default=None
        Regime boundary in units of ``y``; None splits ``y`` by
        :func:`two_means_threshold` on the training rows.
    log_low : bool, default=False
        Fit the low regime on ``log(y)`` (CDWO's rolling regime spans
        decades); needs ``y > 0`` there.
    combine : {"likely", "weighted"}, default="likely"
        Predict the more likely regime's value, or the probability-weighted
        mean of the two (a value neither regime gives, between two modes).
    random_state : int, default=0
    min_regime : int, default=4
        A regime with fewer training rows is not modelled: one forest on all.

    Attributes
    ----------
    threshold_ : float
    classifier_ : CalibratedClassifierCV or None
    regressors_ : tuple of ExtraTreesRegressor

    Examples
    --------
    >>> import numpy as np
    >>> rng = np.random.default_rng(0)
    >>> X = rng.uniform(0, 1, (200, 2))
    >>> y = np.where(X[:, 0] > 0.5, 10.0, 0.0) + X[:, 1]
    >>> m = RegimeRegressor(random_state=0).fit(X, y)
    >>> bool(np.abs(m.predict([[0.9, 0.5], [0.1, 0.5]]) - [10.5, 0.5]).max() < 0.5)
    True
    """

    _parameter_constraints: dict = {
        "threshold": [None, Real],
        "log_low": ["boolean"],
        "combine": [StrOptions({"likely", "weighted"})],
        "random_state": [Interval(Integral, 0, None, closed="left")],
        "min_regime": [Interval(Integral, 2, None, closed="left")],
    }

    def __init__(self, threshold=None, *, log_low=False, combine="likely", random_state=0,
                 min_regime=4):
        self.threshold = threshold
        self.log_low = log_low
        self.combine = combine
        self.random_state = random_state
        self.min_regime = min_regime

    def _forest(self):
        return flexible_model(self.random_state)

    @_fit_context(prefer_skip_nested_validation=True)
    def fit(self, X, y):
        """Label the regimes, fit the classifier and one forest per regime."""
        X, y = validate_data(self, X, y, y_numeric=True)
        thr = two_means_threshold(y) if self.threshold is None else float(self.threshold)
        self.threshold_ = thr
        high = y > thr
        low_ok = ~high & (y > 0) if self.log_low else ~high
        if min(int(high.sum()), int(low_ok.sum())) < self.min_regime:
            self.classifier_ = None
            self.regressors_ = (self._forest().fit(X, y),)
            return self
        forest = ExtraTreesClassifier(n_estimators=N_TREES, min_samples_leaf=2,
                                      random_state=self.random_state, n_jobs=1)
        self.classifier_ = CalibratedClassifierCV(forest, method="sigmoid", cv=3,
                                                  ensemble=False).fit(X, high)
        low_y = np.log(y[low_ok]) if self.log_low else y[low_ok]
        self.regressors_ = (self._forest().fit(X[low_ok], low_y),
                            self._forest().fit(X[high], y[high]))
        return self

    def predict_proba_high(self, X):
        """Calibrated probability of the high regime (0 or 1 when one regime is modelled)."""
        check_is_fitted(self)
        X = validate_data(self, X, reset=False)
        if self.classifier_ is None:
            return np.zeros(X.shape[0])
        return self.classifier_.predict_proba(X)[:, 1]

    def predict(self, X):
        """The more likely regime's value (or the probability-weighted mean)."""
        check_is_fitted(self)
        X = validate_data(self, X, reset=False)
        if self.classifier_ is None:
            return self.regressors_[0].predict(X)
        p = self.classifier_.predict_proba(X)[:, 1]
        low = self.regressors_[0].predict(X)
        low = np.exp(low) if self.log_low else low
        high = self.regressors_[1].predict(X)
        if self.combine == "weighted":
            return p * high + (1 - p) * low
        return np.where(p > 0.5, high, low)
