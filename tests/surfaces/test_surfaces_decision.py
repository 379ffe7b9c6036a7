"""Decision models: CV selection, CV+ intervals, the FitSet contract and the JSON round trip."""

import json

import numpy as np
import pytest
from sklearn.utils.estimator_checks import parametrize_with_checks

from surrogate.errors import InputError
from surrogate.surfaces.decision import CANDIDATES
from surrogate.surfaces.fitset import FitSet
from surrogate.surfaces.regime import RegimeRegressor, two_means_threshold
from surrogate.surfaces.synthetic import synthetic_dataset

STEP = 3.0
PITCH = "pitch_rate_t2_rad_s"


def _above(df):
    """The second regime: fast and stiff crossings (a boundary in (vc, c_AV))."""
    return (df["vc_m_s"] / 10 + df["cav_ns_mm"] / 2.5 > 1.75).to_numpy()


def _data(seed, vc, cav):
    df = synthetic_dataset(seed=seed, vc_levels_m_s=vc, cav_levels_ns_mm=cav)
    df = df.drop(columns=["landing_pitch_deg", "pitch_rate_ballistic_rad_s"])
    df[PITCH] = df[PITCH] + STEP * _above(df)
    return df


VC = np.linspace(6.0, 12.0, 15)
CAV = np.linspace(1.0, 3.0, 15)
N_TRAIN = 300
#: Training rows and fresh rows: disjoint random draws from the dense grid (exchangeable).
ROWS = np.random.default_rng(0).permutation(5 * VC.size * CAV.size)


def _train():
    return _data(0, VC, CAV).iloc[np.sort(ROWS[:N_TRAIN])].reset_index(drop=True)


@pytest.fixture(scope="module")
def fits():
    return FitSet.fit_dataset(_train(), seed=0, cv_folds=5, decision=True)


def _table(fits):
    return fits.decision_table().set_index("metric")


def test_step_response_picks_a_pooled_model(fits):
    row = _table(fits).loc[PITCH]
    assert row["chosen"] in ("flexible", "regime")
    assert row[f"cv_mae_{row['chosen']}"] < 0.8 * row["cv_mae_polynomial"]


def test_smooth_polynomial_response_keeps_the_polynomial(fits):
    assert _table(fits).loc["delta_ec_j", "chosen"] == "polynomial"
    X = [[9.0, 1.6]]
    assert fits.predict("delta_ec_j", 0.05, X) == fits.predict_reference("delta_ec_j", 0.05, X)


def test_table_and_kinds(fits):
    t = fits.decision_table()
    assert set(t["metric"]) == {m for m in fits.metrics}
    for c in CANDIDATES:
        assert np.isfinite(t[f"cv_mae_{c}"]).all() and np.isfinite(t[f"cv_rmse_{c}"]).all()
    assert fits.interval_kinds == ("observation", "confidence", "conformal")
    lv = fits.decision.level_table()
    assert sorted(lv["ho_m"].unique()) == pytest.approx(fits.ho_levels_m)
    assert fits.decision.ho_levels_m.tolist() == pytest.approx(fits.ho_levels_m)


def test_conformal_intervals_cover_fresh_draws(fits):
    inside = []
    for seed in (1, 2):
        df = _data(seed, VC, CAV).iloc[ROWS[N_TRAIN:]]
        for h, grp in df.groupby("ho_m"):
            X = grp[["vc_m_s", "cav_ns_mm"]].to_numpy()
            lo, hi = fits.predict_interval(PITCH, h, X, 0.95, kind="conformal")
            y = grp[PITCH].to_numpy()
            inside.append((y >= lo) & (y <= hi))
    inside = np.concatenate(inside)
    assert inside.size >= 500
    assert 0.90 <= inside.mean() <= 0.99


def test_json_round_trip_is_bitwise(fits, tmp_path):
    path = tmp_path / "fits.json"
    fits.to_json(path)
    back = FitSet.from_json(path)
    X = np.column_stack([np.linspace(6, 12, 50), np.linspace(1, 3, 50)])
    for m in fits.metrics:
        for h in (fits.ho_levels_m[0], 0.05, fits.ho_levels_m[-1]):
            assert np.array_equal(fits.predict(m, h, X), back.predict(m, h, X))
            for a, b in zip(fits.predict_interval(m, h, X, 0.9, kind="conformal"),
                            back.predict_interval(m, h, X, 0.9, kind="conformal"), strict=True):
                assert np.array_equal(a, b)
    assert back.digest() == fits.digest()
    assert "decision" in json.loads(path.read_text())


def test_deterministic_for_a_seed(fits):
    again = FitSet.fit_dataset(_train(), seed=0, cv_folds=5, decision=True)
    assert again.digest() == fits.digest()


def test_without_decision_nothing_changes():
    df = _train()
    plain = FitSet.fit_dataset(df, seed=0, cv_folds=5)
    assert "decision" not in plain.to_dict()
    assert plain.interval_kinds == ("observation", "confidence")
    assert plain.decision_table().empty
    X = [[9.0, 1.6]]
    assert plain.predict(PITCH, 0.05, X) == plain.predict_reference(PITCH, 0.05, X)
    with pytest.raises(InputError, match="kind 'conformal' needs decision models"):
        plain.predict_interval(PITCH, 0.05, X, kind="conformal")


@pytest.mark.parametrize("call, match", [
    (lambda fs: FitSet.fit_dataset(synthetic_dataset(), decision="yes"), "decision must be"),
    (lambda fs: fs.predict_interval(PITCH, 0.05, [[9.0, 1.6]], 0.93, kind="conformal"),
     "conformal intervals are fitted at the levels"),
    (lambda fs: fs.predict(PITCH, 0.5, [[9.0, 1.6]]), "within the fitted heights"),
], ids=["flag", "level", "height"])
def test_bad_option_is_one_line(fits, call, match):
    with pytest.raises(InputError, match=match) as info:
        call(fits)
    assert "\n" not in str(info.value)


def test_two_means_threshold_splits_two_groups():
    y = np.r_[np.zeros(10), np.ones(5) * 4]
    assert two_means_threshold(y) == 2.0


@parametrize_with_checks([RegimeRegressor(), RegimeRegressor(0.0, combine="weighted")])
def test_regime_regressor_is_a_scikit_learn_estimator(estimator, check, monkeypatch):
    monkeypatch.setenv("SCIPY_ARRAY_API", "1")  # run the NumPy array-API check, not skip it
    check(estimator)
