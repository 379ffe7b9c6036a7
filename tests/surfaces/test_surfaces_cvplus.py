"""CV+ intervals against MAPIE's (an independent implementation), and their rank rule."""

import numpy as np
import pytest
from mapie.regression import CrossConformalRegressor
from sklearn.ensemble import ExtraTreesRegressor
from sklearn.linear_model import LinearRegression
from sklearn.model_selection import KFold

from surrogate.errors import InputError
from surrogate.surfaces.cvplus import CVPlus, cv_plus_rank

LEVELS = (0.5, 0.8, 0.9, 0.95, 0.99)


def _data(n, seed):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1, 1, (n, 3))
    y = X @ [1.0, -2.0, 0.5] + np.sin(3 * X[:, 0]) + 0.3 * rng.standard_normal(n)
    return X, y


@pytest.mark.parametrize("estimator", [LinearRegression(),
                                       ExtraTreesRegressor(20, min_samples_leaf=2,
                                                           random_state=0)],
                         ids=["linear", "forest"])
@pytest.mark.parametrize("n", [120, 381])
def test_bounds_equal_mapies_cross_conformal_plus(estimator, n):
    X, y = _data(n, 0)
    Xt, _ = _data(50, 1)
    splits = KFold(5, shuffle=True, random_state=0)
    ours = CVPlus(estimator, splits).fit(X, y)
    levels = ours.levels_reachable(LEVELS)
    ref = CrossConformalRegressor(estimator, confidence_level=list(levels), method="plus",
                                  cv=splits, random_state=0).fit_conformalize(X, y)
    _, pis = ref.predict_interval(Xt)
    for k, lv in enumerate(levels):
        lo, hi = ours.predict_interval(Xt, lv)
        np.testing.assert_allclose(lo, pis[:, 0, k], rtol=0, atol=1e-12)
        np.testing.assert_allclose(hi, pis[:, 1, k], rtol=0, atol=1e-12)


def test_a_level_needs_enough_trials():
    assert cv_plus_rank(99, 0.99) == 99 and cv_plus_rank(98, 0.99) == 99  # > 98: none
    X, y = _data(98, 2)
    cp = CVPlus(LinearRegression(), list(KFold(3, shuffle=True, random_state=0).split(X)))
    cp.fit(X, y)
    assert cp.levels_reachable(LEVELS) == (0.5, 0.8, 0.9, 0.95)
    with pytest.raises(InputError, match="level 0.99 needs at least 99 trials"):
        cp.predict_interval(X[:2], 0.99)


def test_intervals_cover_fresh_draws_at_their_level():
    X, y = _data(400, 3)
    cp = CVPlus(LinearRegression(), list(KFold(5, shuffle=True, random_state=0).split(X)))
    cp.fit(X, y)
    Xt, yt = _data(4000, 4)
    lo, hi = cp.predict_interval(Xt, 0.9)
    assert 0.87 <= np.mean((yt >= lo) & (yt <= hi)) <= 0.95
