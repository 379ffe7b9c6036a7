"""Seeded k-fold CV, brute-force LOO and model selection."""

import numpy as np
import pytest
from sklearn.model_selection import KFold, cross_val_predict
from surfaces_data import grid_xy

from surrogate.errors import InputError
from surrogate.surfaces.crossval import kfold_rmse, kfold_splits
from surrogate.surfaces.estimator import PolynomialSurface
from surrogate.surfaces.selection import (
    CANDIDATE_MODELS,
    GP_NAME,
    best_model,
    compare_models,
    gaussian_process,
)
from surrogate.surfaces.terms import design_matrix, poly_terms


def data(model="poly32", noise=0.2, seed=0):
    rng = np.random.default_rng(seed)
    X = grid_xy()
    t = poly_terms(model)
    y = design_matrix(X, t.array) @ rng.normal(size=t.n_terms) + noise * rng.normal(size=len(X))
    return X, y


def test_folds_are_seeded():
    a = kfold_splits(25, 5, seed=3)
    b = kfold_splits(25, 5, seed=3)
    c = kfold_splits(25, 5, seed=4)
    assert all(np.array_equal(x[1], y[1]) for x, y in zip(a, b, strict=True))
    assert not all(np.array_equal(x[1], y[1]) for x, y in zip(a, c, strict=True))
    X, y = data()
    assert kfold_rmse(PolynomialSurface("poly32"), X, y, seed=3) == kfold_rmse(
        PolynomialSurface("poly32"), X, y, seed=3)


@pytest.mark.parametrize("model", ["poly21", "poly32", "poly23"])
def test_fast_path_equals_scikit_learn(model):
    X, y = data(model)
    ours = kfold_rmse(PolynomialSurface(model), X, y, folds=5, seed=0)
    pred = cross_val_predict(PolynomialSurface(model, normalize=True), X, y,
                             cv=KFold(5, shuffle=True, random_state=0))
    assert ours == pytest.approx(np.sqrt(np.mean((y - pred) ** 2)), rel=1e-9)


@pytest.mark.filterwarnings("ignore::sklearn.exceptions.ConvergenceWarning")
def test_generic_path_for_other_estimators():
    X, y = data(noise=0.01)
    robust = kfold_rmse(PolynomialSurface("poly32", robust="bisquare"), X, y)
    plain = kfold_rmse(PolynomialSurface("poly32"), X, y)
    assert robust == pytest.approx(plain, rel=0.5)
    assert np.isfinite(kfold_rmse(gaussian_process(0), X, y))
    assert kfold_rmse(gaussian_process(0), X, y) < 10 * plain


def test_folds_must_fit_in_the_data():
    X, y = data()
    with pytest.raises(InputError, match="cv_folds = 30 is more than the n = 25 points"):
        kfold_rmse(PolynomialSurface("poly21"), X, y, folds=30)


def test_model_selection_finds_the_true_form_and_scores_nan_when_unfittable():
    X, y = data("poly23", noise=0.01)
    scores = compare_models(X, y, seed=0)
    assert set(scores) == set(CANDIDATE_MODELS)
    assert best_model(scores) in ("poly23", "poly33")
    few = compare_models(X[:12], y[:12], seed=0)  # 9-10 training points: cubic sets fail
    assert np.isnan(few["poly33"])
    assert best_model(few) is not None and not np.isnan(few[best_model(few)])


def test_ties_go_to_fewer_terms_and_gp_is_optional():
    assert best_model({"poly33": 1.0, "poly22": 1.0, "poly11": 2.0}) == "poly22"
    assert best_model({"poly22": float("nan")}) is None
    X, y = data("poly21", noise=0.05)
    scores = compare_models(X, y, ("poly21", "poly32"), gp=True, seed=0)
    assert GP_NAME in scores and np.isfinite(scores[GP_NAME])
