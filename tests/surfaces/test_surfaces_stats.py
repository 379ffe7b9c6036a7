"""Fit statistics against an independent implementation (statsmodels) and brute force."""

import numpy as np
import pytest
import statsmodels.api as sm
from surfaces_data import dataset_param, grid_xy, level_designs, load

from surrogate.errors import InputError
from surrogate.surfaces.crossval import loo_rmse_bruteforce
from surrogate.surfaces.estimator import PolynomialSurface
from surrogate.surfaces.stats import goodness_of_fit
from surrogate.surfaces.terms import design_matrix, poly_terms

REL = 1e-8


def rel_err(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    scale = np.maximum(np.abs(b), 1e-300)
    return float(np.max(np.abs(a - b) / scale))


def reference(X, y, model, weights=None):
    Z = design_matrix(X, poly_terms(model).array)
    res = (sm.OLS(y, Z) if weights is None else sm.WLS(y, Z, weights=weights)).fit()
    return res, Z


def assert_matches_statsmodels(s, res):
    assert rel_err(s.coef_, res.params) < REL
    ci = res.conf_int(alpha=0.05)
    low, high = s.confint(0.95)
    assert rel_err(low, ci[:, 0]) < REL and rel_err(high, ci[:, 1]) < REL
    assert rel_err(s.sse_, res.ssr) < REL
    assert rel_err(s.rsquare_, res.rsquared) < REL
    assert rel_err(s.adjrsquare_, res.rsquared_adj) < REL
    assert rel_err(s.rmse_, np.sqrt(res.scale)) < REL
    assert s.dfe_ == int(res.df_resid)


def known_data(model, seed=0, noise=0.05):
    rng = np.random.default_rng(seed)
    X = grid_xy()
    t = poly_terms(model)
    coef = rng.normal(size=t.n_terms)
    y = design_matrix(X, t.array) @ coef + noise * rng.normal(size=len(X))
    return X, y, coef


@pytest.mark.parametrize("model", ["poly21", "poly32", "poly23", "poly33", "poly13"])
@pytest.mark.parametrize("normalize", [False, True], ids=["raw", "normalize"])
@pytest.mark.parametrize("weighted", [False, True], ids=["ols", "wls"])
def test_synthetic_known_coefficients_match_statsmodels(model, normalize, weighted):
    X, y, _ = known_data(model)
    w = np.random.default_rng(3).uniform(0.5, 2.0, len(y)) if weighted else None
    s = PolynomialSurface(model, normalize=normalize).fit(X, y, sample_weight=w)
    res, _ = reference(X, y, model, w)
    assert_matches_statsmodels(s, res)


@pytest.mark.parametrize("model", ["poly21", "poly32", "poly23"])
def test_noise_free_fit_recovers_known_coefficients(model):
    X, y, coef = known_data(model, noise=0.0)
    s = PolynomialSurface(model).fit(X, y)
    np.testing.assert_allclose(s.coef_, coef, rtol=1e-9, atol=1e-9)


def test_known_coefficients_inside_their_intervals():
    inside = 0
    total = 0
    for seed in range(20):
        X, y, coef = known_data("poly32", seed=seed, noise=0.2)
        low, high = PolynomialSurface("poly32").fit(X, y).confint()
        inside += int(np.sum((coef >= low) & (coef <= high)))
        total += coef.size
    assert 0.88 < inside / total <= 1.0


@dataset_param()
def test_dataset_fits_match_statsmodels(dataset_name):
    """Every metric at every height of the synthetic (and committed paper) dataset."""
    n = 0
    for metric, _h, X, y in level_designs(load(dataset_name)):
        model = {"delta_ec_j": "poly21", "pitch_rate_t2_rad_s": "poly32", "cdwo_s": "poly23",
                 "dxw_max_m": "poly22"}.get(metric)
        if model is None:  # the landing pitch: no reference form
            continue
        s = PolynomialSurface(model, normalize=True).fit(X, y)
        res, _ = reference(X, y, model)
        assert_matches_statsmodels(s, res)
        n += 1
    assert n >= 20


@pytest.mark.parametrize("kind", ["observation", "functional"])
def test_prediction_intervals_match_statsmodels(kind):
    X, y, _ = known_data("poly32", noise=0.3)
    s = PolynomialSurface("poly32", normalize=True).fit(X, y)
    res, _ = reference(X, y, "poly32")
    Xn = np.array([[4.5, 0.6], [10.0, 2.0], [14.0, 6.0]])
    frame = res.get_prediction(design_matrix(Xn, poly_terms("poly32").array)).summary_frame(
        alpha=0.05)
    low, high = s.predint(Xn, 0.95, kind)
    key = "obs_ci" if kind == "observation" else "mean_ci"
    assert rel_err(low, frame[f"{key}_lower"]) < REL
    assert rel_err(high, frame[f"{key}_upper"]) < REL


@pytest.mark.parametrize("weighted", [False, True], ids=["ols", "wls"])
@pytest.mark.parametrize("model", ["poly21", "poly32", "poly23"])
def test_closed_form_loo_equals_brute_force(model, weighted):
    X, y, _ = known_data(model, noise=0.3)
    w = np.random.default_rng(4).uniform(0.5, 2.0, len(y)) if weighted else None
    s = PolynomialSurface(model).fit(X, y, sample_weight=w)
    brute = loo_rmse_bruteforce(PolynomialSurface(model), X, y, sample_weight=w)
    assert rel_err(s.loo_rmse_, brute) < 1e-9
    sst = np.sum((w if w is not None else 1.0) * (y - np.average(y, weights=w)) ** 2)
    wsum = np.sum(w) if w is not None else len(y)
    assert rel_err(s.q2_, 1 - s.loo_rmse_**2 * wsum / sst) < 1e-9


@dataset_param()
def test_closed_form_loo_equals_brute_force_on_datasets(dataset_name):
    """Where a point has leverage 1 the closed form is inf and a refit is impossible."""
    for _, _, X, y in level_designs(load(dataset_name), metrics=("pitch_rate_t2_rad_s",)):
        s = PolynomialSurface("poly32", normalize=True).fit(X, y)
        if np.isfinite(s.loo_rmse_):
            brute = loo_rmse_bruteforce(PolynomialSurface("poly32"), X, y)
            assert rel_err(s.loo_rmse_, brute) < 1e-8
        else:
            with pytest.raises(InputError, match="rank-deficient"):
                loo_rmse_bruteforce(PolynomialSurface("poly32"), X, y)


def test_goodness_of_fit_definitions():
    y = np.array([1.0, 3.0, 2.0, 5.0, 4.0, 6.0])
    f = np.array([1.2, 2.5, 2.4, 4.6, 4.4, 5.9])
    w = np.array([1.0, 2.0, 1.0, 0.5, 1.0, 3.0])
    g = goodness_of_fit(y, f, w, n_params=2)
    ybar = np.sum(w * y) / np.sum(w)
    sse = np.sum(w * (y - f) ** 2)
    r2 = 1 - sse / np.sum(w * (y - ybar) ** 2)
    assert g.sse == pytest.approx(sse, rel=1e-14)
    assert g.rsquare == pytest.approx(r2, rel=1e-14)
    assert g.dfe == 4
    assert g.adjrsquare == pytest.approx(1 - (1 - r2) * 5 / 4, rel=1e-14)
    assert g.rmse == pytest.approx(np.sqrt(sse / 4), rel=1e-14)
