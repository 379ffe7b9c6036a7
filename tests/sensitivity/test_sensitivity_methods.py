"""The SALib wrappers reproduce the library's own indices and the Ishigami reference."""

from __future__ import annotations

import numpy as np
import pytest
from SALib.analyze import morris as salib_morris
from SALib.analyze import sobol as salib_sobol
from SALib.sample import morris as salib_morris_sample
from SALib.sample import sobol as salib_sobol_sample
from SALib.test_functions import Ishigami

from surrogate.sensitivity.methods import (
    morris_indices,
    morris_sample,
    problem_of,
    sobol_indices,
    sobol_sample,
)

PROBLEM = problem_of(["x1", "x2", "x3"], [(-np.pi, np.pi)] * 3)
# Ishigami (a = 7, b = 0.1): analytic first-order and total indices
S1_EXACT = np.array([0.3139, 0.4424, 0.0])
ST_EXACT = np.array([0.5576, 0.4424, 0.2437])


def test_sobol_indices_match_salib_and_the_analytic_ishigami_values():
    X = sobol_sample(PROBLEM, 1024, seed=3)
    ref_X = salib_sobol_sample.sample(PROBLEM, 1024, calc_second_order=False, seed=3)
    np.testing.assert_array_equal(X, ref_X)
    Y = Ishigami.evaluate(X)
    ours = sobol_indices(PROBLEM, Y, seed=3)
    ref = salib_sobol.analyze(PROBLEM, Y, calc_second_order=False, seed=3)
    np.testing.assert_allclose(ours["S1"], ref["S1"])
    np.testing.assert_allclose(ours["ST"], ref["ST"])
    # the analytic values lie within a few bootstrap half-widths
    assert np.all(np.abs(ours["S1"] - S1_EXACT) < 3 * ours["S1_conf"] + 0.02)
    assert np.all(np.abs(ours["ST"] - ST_EXACT) < 3 * ours["ST_conf"] + 0.02)
    assert ours["n_base"] == 1024


def test_morris_indices_match_salib_and_rank_ishigami():
    X = morris_sample(PROBLEM, 200, levels=4, seed=5)
    np.testing.assert_array_equal(X, salib_morris_sample.sample(PROBLEM, 200, num_levels=4,
                                                                seed=5))
    Y = Ishigami.evaluate(X)
    ours = morris_indices(PROBLEM, X, Y, levels=4, seed=5)
    ref = salib_morris.analyze(PROBLEM, X, Y, num_levels=4, seed=5)
    np.testing.assert_allclose(ours["mu_star"], ref["mu_star"])
    np.testing.assert_allclose(ours["sigma"], ref["sigma"])
    # x3 acts only through its interaction with x1: its mean effect mu is near 0,
    # but its |effect| mu* and spread sigma are not
    assert abs(ours["mu"][2]) < 0.2 * ours["mu_star"][2]
    assert ours["mu_star"][2] > 1.0 and ours["sigma"][2] > 1.0
    assert ours["n_trajectories"] == 200


def test_morris_leaves_out_only_the_trajectories_with_a_missing_output():
    X = morris_sample(PROBLEM, 20, seed=1)
    Y = Ishigami.evaluate(X)
    Y_nan = Y.copy()
    Y_nan[4 * 2 + 1] = np.nan  # trajectory 2 (of 4 points each)
    with_nan = morris_indices(PROBLEM, X, Y_nan, seed=1)
    keep = np.ones(len(Y), bool)
    keep[8:12] = False
    without = morris_indices(PROBLEM, X[keep], Y[keep], seed=1)
    assert with_nan["n_trajectories"] == 19
    np.testing.assert_allclose(with_nan["mu_star"], without["mu_star"])


def test_sobol_leaves_out_only_the_base_samples_with_a_missing_output():
    X = sobol_sample(PROBLEM, 64, seed=0)
    Y = Ishigami.evaluate(X)
    Y[5 * 5 + 2] = np.nan
    r = sobol_indices(PROBLEM, Y, seed=0)
    assert r["n_base"] == 63 and np.all(np.isfinite(r["S1"]))


@pytest.mark.parametrize("value", [np.nan, 1.0], ids=["all-missing", "constant"])
def test_sobol_of_a_constant_or_missing_output_is_nan(value):
    X = sobol_sample(PROBLEM, 8, seed=0)
    r = sobol_indices(PROBLEM, np.full(len(X), value))
    assert np.all(np.isnan(r["S1"]))
