"""Split-conformal factors of the closed-loop calibration."""

import math

import numpy as np
import pytest

from surrogate.errors import InputError
from surrogate.surfaces.calibration import (
    MIN_BAND_POINTS,
    Calibration,
    conformal_factor,
    scores_of,
)


def test_factor_is_the_finite_sample_quantile():
    r = np.arange(1, 20, dtype=float)  # 19 scores: ceil(20 x 0.95) = 19th smallest
    assert conformal_factor(r, 0.95) == 19.0
    assert conformal_factor(r, 0.5) == 10.0  # ceil(20 x 0.5) = 10th
    assert math.isnan(conformal_factor(r[:10], 0.95))  # ceil(11 x 0.95) = 11 > 10
    assert conformal_factor([np.nan, 2.0, 1.0], 0.5) == 2.0  # NaN dropped: ceil(3 x 0.5) = 2nd


def test_scores_are_distances_in_half_widths():
    r = scores_of([1.0, 3.0, 0.0, 5.0], [0.0, 0.0, 0.0, 1.0], [2.0, 2.0, 2.0, 1.0])
    assert r[:3].tolist() == [0.0, 2.0, 1.0]
    assert math.isnan(r[3])  # no width: undefined


def _two_bands(rng, n, scale_a, scale_b):
    h = np.r_[np.full(n, 0.02), np.full(n, 0.07)]
    r = np.abs(rng.standard_normal(2 * n)) * np.r_[np.full(n, scale_a), np.full(n, scale_b)]
    return h, r


def test_band_factors_restore_coverage_where_the_intervals_were_too_narrow():
    # CV+ intervals of half-width 1 around 0; the outcomes' spread is 0.5 in one band
    # and 3 in the other: the calibrated intervals cover about 95 % of new outcomes in each
    rng = np.random.default_rng(1)
    h, r = _two_bands(rng, 200, 0.5, 3.0)
    cal = Calibration.fit({"m": r}, {"m": h}, [0.0, 0.05, 0.1], levels=(0.95,))
    h2, r2 = _two_bands(rng, 4000, 0.5, 3.0)
    y = r2 * np.where(rng.random(h2.size) < 0.5, -1.0, 1.0)
    lo, hi = cal.apply("m", 0.95, h2, -np.ones(h2.size), np.ones(h2.size))
    inside = (y >= lo) & (y <= hi)
    for band in (h2 < 0.05, h2 > 0.05):
        assert 0.92 <= inside[band].mean() <= 0.98
    assert cal.n["m"] == {"all": 400, "bands": [200, 200]}
    f = cal.factor("m", 0.95, [0.02, 0.07])
    assert f[0] < 1.5 < 4.0 < f[1]  # 1.96 x 0.5 and 1.96 x 3 in expectation


def test_a_thin_band_takes_the_factor_of_all_points():
    rng = np.random.default_rng(2)
    h = np.r_[np.full(100, 0.02), np.full(MIN_BAND_POINTS - 1, 0.07)]
    r = np.abs(rng.standard_normal(h.size))
    cal = Calibration.fit({"m": r}, {"m": h}, [0.0, 0.05, 0.1], levels=(0.95,))
    assert cal.factors["m"]["0.95"]["bands"][1] is None
    assert cal.factor("m", 0.95, [0.07])[0] == cal.factors["m"]["0.95"]["all"]
    # a metric or level not calibrated keeps the CV+ interval
    assert cal.factor("other", 0.95, [0.02])[0] == 1.0
    assert cal.factor("m", 0.99, [0.02])[0] == 1.0


def test_round_trip_and_bad_input():
    rng = np.random.default_rng(3)
    h, r = _two_bands(rng, 50, 1.0, 2.0)
    cal = Calibration.fit({"m": {0.9: r, 0.95: r}}, {"m": h}, [0.0, 0.05, 0.1], (0.9, 0.95))
    back = Calibration.from_dict(cal.to_dict())
    assert np.array_equal(back.factor("m", 0.9, h), cal.factor("m", 0.9, h))
    with pytest.raises(InputError, match="one score per point"):
        Calibration.fit({"m": r[:3]}, {"m": h}, [0.0, 0.1], (0.95,))
