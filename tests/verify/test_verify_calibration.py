"""Intervals calibrated on closed-loop outcomes: fitted on one set of points, checked on another."""

import numpy as np
import pandas as pd
import pytest

from surrogate.errors import InputError
from surrogate.surfaces.fitset import FitSet
from surrogate.surfaces.synthetic import synthetic_dataset
from surrogate.verify.calibration import calibrate_fits
from surrogate.verify.coverage import coverage_stats, predict_intervals

M = "delta_ec_j"


@pytest.fixture(scope="module")
def fits():
    df = synthetic_dataset(seed=0, vc_levels_m_s=np.linspace(6, 12, 6),
                           cav_levels_ns_mm=np.linspace(1, 3, 6))
    return FitSet.fit_dataset(df.drop(columns=["landing_pitch_deg",
                                               "pitch_rate_ballistic_rad_s"]),
                              seed=0, cv_folds=5, decision=True)


def _points(fits, seed, n, shift_sd):
    """Closed-loop-like points between the fitted heights whose outcome departs from
    the fits by noise of ``shift_sd`` (what the DoE's folds do not see)."""
    rng = np.random.default_rng(seed)
    lv = fits.ho_levels_m
    ho = rng.uniform(lv[0], lv[-1], n)
    vc, cav = rng.uniform(6, 12, n), rng.uniform(1, 3, n)
    y = np.array([fits.predict(M, h, [[v, c]])[0] for h, v, c in zip(ho, vc, cav, strict=True)])
    return pd.DataFrame({"ho_m": ho, "vc_m_s": vc, "cav_ns_mm": cav, "tau_nm": np.nan,
                         "torque_policy": "hold-speed", "status": "ok",
                         M: y + shift_sd * rng.standard_normal(n)})


def _coverage(fits, df):
    lo, hi = predict_intervals(fits, df.vc_m_s.values, df.ho_m.values, df.cav_ns_mm.values,
                               df.tau_nm.values, (M,), "conformal")[M]
    return coverage_stats(df[M], lo, hi)["coverage"]


def test_calibration_on_one_closed_loop_covers_the_next(fits):
    cal_set, test_set = _points(fits, 1, 300, 4.0), _points(fits, 2, 2000, 4.0)
    before = _coverage(fits, test_set)
    digest = fits.digest()
    cal = calibrate_fits(fits, [cal_set])
    after = _coverage(fits, test_set)
    assert before < 0.85  # the CV+ intervals do not see the shift
    assert 0.92 <= after <= 0.98
    assert cal.factor(M, 0.95, [fits.ho_levels_m[0]])[0] > 1.0
    assert fits.digest() != digest  # the calibration is part of the fits
    back = FitSet.from_dict(fits.to_dict())
    assert _coverage(back, test_set) == after


def test_needs_decision_models():
    df = synthetic_dataset(seed=0)
    plain = FitSet.fit_dataset(df, seed=0, cv_folds=5)
    with pytest.raises(InputError, match="decision = true"):
        calibrate_fits(plain, [pd.DataFrame()])


def test_a_level_the_data_cannot_reach_is_a_one_line_error():
    df = synthetic_dataset(seed=0, vc_levels_m_s=[6.0, 8.0, 10.0, 12.0],
                           cav_levels_ns_mm=[1.0, 2.0, 3.0, 4.0])
    small = FitSet.fit_dataset(df.drop(columns=["landing_pitch_deg",
                                                "pitch_rate_ballistic_rad_s"]),
                               seed=0, cv_folds=3, decision=True)
    n = int(np.isfinite(small.decision.rows[M]).sum())
    assert n < 100
    lo, hi = small.predict_interval(M, 0.05, [[9.0, 2.0]], level=0.95, kind="conformal")
    assert lo[0] < hi[0]
    with pytest.raises(InputError, match=r"level 0.99 needs at least 99 trials") as err:
        small.predict_interval(M, 0.05, [[9.0, 2.0]], level=0.99, kind="conformal")
    assert "\n" not in str(err.value)


def test_each_closed_loop_is_scored_by_the_fits_checked_on_it(fits):
    frame = _points(fits, 3, 300, 4.0)
    other = FitSet.from_dict(fits.to_dict())
    own = calibrate_fits(fits, [frame])
    carried = calibrate_fits(other, [frame], scored_by=[fits])
    assert carried.factors == own.factors and carried.n == own.n
    with pytest.raises(InputError, match="one fits per frame"):
        calibrate_fits(other, [frame, frame], scored_by=[fits])
