"""FitSet: per-height fits of a dataset, the optimiser's contract, FITS.json, between heights."""

import json

import numpy as np
import pandas as pd
import pytest
from surfaces_data import dataset_param, load

from surrogate.errors import InputError
from surrogate.surfaces import FitSet, PolynomialSurface
from surrogate.surfaces.dataset import prepare_dataset
from surrogate.surfaces.record import ENTRY_KEYS
from surrogate.surfaces.selection import best_model
from surrogate.surfaces.synthetic import synthetic_dataset, true_polynomial
from surrogate.surfaces.terms import evaluate_polynomial

METRICS = ("delta_ec_j", "pitch_rate_t2_rad_s", "cdwo_s", "dxw_max_m")
PAPER_FORMS = {"delta_ec_j": "poly21", "pitch_rate_t2_rad_s": "poly32", "cdwo_s": "poly23"}


@pytest.fixture(scope="module")
def fitsets():
    """One FitSet per dataset (fitted once per test module)."""
    cache = {}

    def get(name):
        if name not in cache:
            df = load(name)
            cache[name] = (df, FitSet.fit_dataset(df, seed=0, cv_folds=5))
        return cache[name]

    return get


@pytest.fixture(scope="module")
def torque_fitset():
    df = synthetic_dataset(seed=1, torque_levels_nm=(0.2, 0.5, 0.8))
    return df, FitSet.fit_dataset(df, seed=0)


@dataset_param()
def test_contract_attributes(fitsets, dataset_name):
    df, fs = fitsets(dataset_name)
    # the simulator's data also has the landing pitch (an optional metric)
    assert fs.metrics[:len(METRICS)] == METRICS
    assert set(fs.metrics[len(METRICS):]) <= {"landing_pitch_deg", "pitch_rate_ballistic_rad_s"}
    levels = np.sort(df.ho_m.round(9).unique())
    np.testing.assert_array_equal(fs.ho_levels_m, levels)
    assert isinstance(fs.dxw_limit_m, float) and fs.dxw_limit_m == df.dxw_limit_m.iloc[0]
    assert fs.has_torque_factor is False
    for m in METRICS:
        assert fs.variables(m) == ("vc_m_s", "cav_ns_mm")
    ok = df[df.status == "ok"]
    assert fs.design_box == {"vc_m_s": (ok.vc_m_s.min(), ok.vc_m_s.max()),
                             "cav_ns_mm": (ok.cav_ns_mm.min(), ok.cav_ns_mm.max())}
    assert len(fs.digest()) == 64


@dataset_param()
def test_entries_hold_the_required_keys_and_paper_models(fitsets, dataset_name):
    df, fs = fitsets(dataset_name)
    payload = fs.to_dict()
    for entry in payload["fits"]:
        assert set(ENTRY_KEYS) <= set(entry)
        if entry["metric"] in PAPER_FORMS:
            assert entry["model"] == PAPER_FORMS[entry["metric"]]
        elif entry["metric"].startswith("pitch_rate_ballistic_rad_s"):  # eq. 3's forms
            assert entry["model"] == ("poly321" if "@" in entry["metric"] else "poly32")
        else:  # the constraint: model chosen by CV
            assert entry["model"] == best_model(entry["selection"])
    failed = int((df.status != "ok").sum())
    assert payload["info"]["source"]["n_excluded"] == failed
    assert sum(f.n for f in fs.entries if f.metric == "cdwo_s") == len(df) - failed
    names = fs.entry("delta_ec_j", fs.ho_levels_m[0]).names
    assert names == ("e00", "e10", "e01", "e20", "e11")
    assert fs.entry("cdwo_s", fs.ho_levels_m[0]).names[-1] == "d03"


@dataset_param()
def test_entries_equal_the_estimator_on_each_height(fitsets, dataset_name):
    df, fs = fitsets(dataset_name)
    data = prepare_dataset(df)
    for f in fs.entries:
        X, y = data.design(f.metric, data.rows_for(f.metric, f.ho_m))
        s = PolynomialSurface(f.model, normalize=True).fit(X, y)
        np.testing.assert_array_equal(f.coefficients, s.coef_)
        assert (f.sse, f.rsquare, f.dfe, f.adjrsquare, f.rmse, f.n) == (
            s.sse_, s.rsquare_, s.dfe_, s.adjrsquare_, s.rmse_, s.n_)


@dataset_param()
def test_json_round_trip_gives_identical_predictions(fitsets, dataset_name, tmp_path):
    _, fs = fitsets(dataset_name)
    path = tmp_path / "FITS.json"
    fs.to_json(path)
    text = path.read_text()
    assert "NaN" not in text and "Infinity" not in text
    json.loads(text)
    back = FitSet.from_json(path)
    assert back.digest() == fs.digest()
    X = np.column_stack([np.linspace(3, 15, 13), np.linspace(0.4, 6.4, 13)])
    lo, hi = fs.ho_levels_m[0], fs.ho_levels_m[-1]
    for m in fs.metrics:
        for h in [*fs.ho_levels_m, 0.5 * (lo + hi), lo + 0.123 * (hi - lo)]:
            np.testing.assert_array_equal(back.predict(m, h, X), fs.predict(m, h, X))
            for a, b in zip(back.predict_interval(m, h, X), fs.predict_interval(m, h, X),
                            strict=True):
                np.testing.assert_array_equal(a, b)


@dataset_param()
def test_between_heights_is_linear_interpolation_and_a_polynomial(fitsets, dataset_name):
    _, fs = fitsets(dataset_name)
    X = np.column_stack([np.linspace(3, 15, 9), np.linspace(6.4, 0.4, 9)])
    levels = fs.ho_levels_m
    for m in fs.metrics:
        for a, b in zip(levels[:-1], levels[1:], strict=True):
            for lam in (0.25, 0.6):
                h = a + lam * (b - a)
                exps, coef = fs.polynomial(m, h)
                assert exps.dtype.kind == "i" and exps.shape == (coef.size, 2)
                direct = evaluate_polynomial(exps, coef, X)
                interp = (1 - lam) * fs.predict(m, a, X) + lam * fs.predict(m, b, X)
                np.testing.assert_allclose(direct, interp, rtol=1e-9,
                                           atol=1e-9 * np.abs(interp).max())
                np.testing.assert_array_equal(fs.predict(m, h, X), direct)
                la, ha = fs.predict_interval(m, a, X)
                lb, hb = fs.predict_interval(m, b, X)
                low, high = fs.predict_interval(m, h, X)
                np.testing.assert_allclose(low, (1 - lam) * la + lam * lb, rtol=1e-12)
                np.testing.assert_allclose(high, (1 - lam) * ha + lam * hb, rtol=1e-12)
                assert np.all(low <= direct) and np.all(direct <= high)


def test_outside_the_fitted_range_is_refused(fitsets):
    _, fs = fitsets("synthetic")
    top = fs.ho_levels_m[-1]
    with pytest.raises(InputError, match=r"ho_m must be within the fitted heights \[0.018625, "
                                         r"0.0745\] m, got 0.08"):
        fs.polynomial("cdwo_s", 0.08)
    with pytest.raises(InputError, match="not fitted"):
        fs.predict("speed_loss_m_s", top, [[9.0, 1.6]])
    with pytest.raises(InputError, match=r"shape \(n, 2\)"):
        fs.predict("cdwo_s", top, [[9.0, 1.6, 0.1]])


def test_leave_one_height_out_is_reported(fitsets):
    df, fs = fitsets("synthetic")
    loho = fs.between_heights_table()
    assert set(loho.metric) == set(METRICS)
    assert len(loho) == 4 * (fs.ho_levels_m.size - 2)
    row = loho[(loho.metric == "cdwo_s")].iloc[0]
    levels = fs.ho_levels_m
    k = int(np.flatnonzero(np.isclose(levels, row.ho_m))[0])
    data = prepare_dataset(df)
    X, y = data.design("cdwo_s", data.rows_for("cdwo_s", levels[k]))
    lam = (levels[k] - levels[k - 1]) / (levels[k + 1] - levels[k - 1])
    pred = (1 - lam) * fs.predict("cdwo_s", levels[k - 1], X) + lam * fs.predict(
        "cdwo_s", levels[k + 1], X)
    assert row.rmse == pytest.approx(np.sqrt(np.mean((y - pred) ** 2)), rel=1e-12)


def test_synthetic_truth_is_recovered(fitsets):
    _, fs = fitsets("synthetic")
    for h in fs.ho_levels_m:
        f = fs.entry("pitch_rate_t2_rad_s", h)
        _, true = true_polynomial("pitch_rate_t2_rad_s", h)
        inside = (true >= f.ci95_low) & (true <= f.ci95_high)
        assert inside.mean() >= 0.75


def test_selection_reports_whether_the_paper_form_is_best(fitsets):
    _, fs = fitsets("synthetic")
    sel = fs.selection_table()
    paper = sel[sel.metric.isin(PAPER_FORMS)]
    assert len(paper) == 15
    for _, row in paper.iterrows():
        assert row.reference == PAPER_FORMS[row.metric]
        assert row.reference_is_best == (row.best == row.reference)
        assert row.best_cv_rmse <= row.reference_cv_rmse
    rows = fs.to_dict()["selection"]["rows"]
    assert len(rows) == len(sel)


def test_seed_determines_everything():
    df = synthetic_dataset(seed=2)
    a = FitSet.fit_dataset(df, seed=7, select=False)
    b = FitSet.fit_dataset(df, seed=7, select=False)
    c = FitSet.fit_dataset(df, seed=8, select=False)
    assert a.digest() == b.digest() != c.digest()


def test_torque_factor_adds_the_tau_aware_pitch_model(torque_fitset):
    df, fs = torque_fitset
    assert fs.has_torque_factor
    tau = "pitch_rate_t2_rad_s@tau"
    assert fs.metrics[len(METRICS)] == tau
    # every metric gets a torque-aware model beside its hold-speed one
    assert fs.metrics[len(METRICS) + 1:] == tuple(m + "@tau" for m in METRICS if m != tau[:-4])
    assert fs.variables(tau) == ("vc_m_s", "cav_ns_mm", "tau_nm")
    assert fs.design_box["tau_nm"] == (df.tau_mean_nm.min(), df.tau_mean_nm.max())
    h = fs.ho_levels_m[2]
    f = fs.entry(tau, h)
    assert f.model == "poly321" and f.n == 100
    exps, coef = fs.polynomial(tau, h)
    assert exps.shape == (15, 3)
    assert fs.entry("pitch_rate_t2_rad_s", h).n == 25  # hold-speed trials only
    X = np.array([[9.0, 1.6, 0.4], [12.0, 3.2, 0.7]])
    np.testing.assert_array_equal(fs.predict(tau, h, X), evaluate_polynomial(exps, coef, X))


def test_nonnegative_option_constrains_the_prediction():
    df = synthetic_dataset(seed=0)
    df["cdwo_s"] = df["cdwo_s"] - 0.004  # the LS surface dips below zero
    free = FitSet.fit_dataset(df, select=False)
    fs = FitSet.fit_dataset(df, nonnegative=("cdwo_s",), select=False)
    V, C = np.meshgrid(np.linspace(3, 15, 11), np.linspace(0.4, 6.4, 11))
    X = np.column_stack([V.ravel(), C.ravel()])
    dips = [free.predict("cdwo_s", h, X).min() for h in fs.ho_levels_m]
    assert min(dips) < 0
    for h in fs.ho_levels_m:
        assert fs.predict("cdwo_s", h, X).min() >= -1e-9
        assert fs.entry("cdwo_s", h).options["prediction_min"] == 0.0
    np.testing.assert_array_equal(fs.predict("delta_ec_j", 0.05, X),
                                  free.predict("delta_ec_j", 0.05, X))


def _one_line(exc_info):
    msg = str(exc_info.value)
    assert "\n" not in msg
    return msg


def test_missing_column_is_named():
    df = synthetic_dataset().drop(columns=["cdwo_s"])
    with pytest.raises(InputError) as exc:
        FitSet.fit_dataset(df)
    assert "cdwo_s" in _one_line(exc)


def test_nan_in_an_ok_trial_is_named():
    df = synthetic_dataset()
    df.loc[17, "pitch_rate_t2_rad_s"] = np.nan
    with pytest.raises(InputError) as exc:
        FitSet.fit_dataset(df)
    msg = _one_line(exc)
    assert "pitch_rate_t2_rad_s" in msg and "NaN" in msg and "17" in msg


def test_failed_trials_may_hold_nan_and_are_counted():
    df = synthetic_dataset(n_failed=6)
    fs = FitSet.fit_dataset(df, select=False)
    assert fs.info["source"]["excluded"] == {"did-not-cross": 3, "diverged": 3}
    assert sum(f.n_excluded for f in fs.entries if f.metric == "delta_ec_j") == 6


def test_too_few_points_at_a_height_names_n_terms_and_height():
    df = synthetic_dataset(vc_levels_m_s=(3.0, 9.0, 15.0), cav_levels_ns_mm=(0.4, 1.6, 6.4))
    with pytest.raises(InputError) as exc:
        FitSet.fit_dataset(df)
    msg = _one_line(exc)
    assert "pitch_rate_t2_rad_s at ho_m = 0.018625 m" in msg
    assert "9 terms" in msg and "n = 9" in msg


def test_rank_deficient_height_names_the_variable():
    df = synthetic_dataset(vc_levels_m_s=(3.0, 9.0, 15.0),
                           cav_levels_ns_mm=(0.4, 0.8, 1.6, 3.2, 6.4))
    with pytest.raises(InputError) as exc:
        FitSet.fit_dataset(df)
    msg = _one_line(exc)
    assert "rank-deficient" in msg and "vc_m_s takes 3 distinct values" in msg


@pytest.mark.parametrize("change,match", [
    (lambda d: d.assign(status="weird"), "unknown value 'weird'"),
    (lambda d: d.assign(status="failed"), "no trial of status 'ok'"),
    (lambda d: d.assign(dxw_limit_m=np.arange(len(d))), "one value"),
    (lambda d: d.assign(vc_m_s="fast"), "non-numeric"),
], ids=["status", "no-ok", "limit", "non-numeric"])
def test_bad_datasets(change, match):
    with pytest.raises(InputError, match=match):
        FitSet.fit_dataset(change(synthetic_dataset()))


def test_bad_options():
    df = synthetic_dataset()
    with pytest.raises(InputError, match="unknown metric"):
        FitSet.fit_dataset(df, models={"speed": "poly11"})
    with pytest.raises(InputError, match="poly"):
        FitSet.fit_dataset(df, models={"cdwo_s": "poly99"})
    with pytest.raises(InputError, match="cv_folds"):
        FitSet.fit_dataset(df, cv_folds=1)
    with pytest.raises(InputError, match="DataFrame"):
        FitSet.fit_dataset(df.to_numpy())


def test_malformed_json_is_refused(tmp_path):
    p = tmp_path / "x.json"
    p.write_text("{}")
    with pytest.raises(InputError, match="not a surrogate-fits file"):
        FitSet.from_json(p)
    p.write_text("{nope")
    with pytest.raises(InputError, match="not valid JSON"):
        FitSet.from_json(p)
    with pytest.raises(InputError, match="does not exist"):
        FitSet.from_json(tmp_path / "missing.json")


def test_tables_have_one_row_per_fit(fitsets):
    _, fs = fitsets("synthetic")
    t = fs.table()
    assert len(t) == 20 and list(t.columns[:3]) == ["metric", "ho_m", "model"]
    c = fs.coefficient_table()
    assert len(c) == sum(f.n_terms for f in fs.entries)
    assert isinstance(t, pd.DataFrame)


@pytest.mark.parametrize("options", [{"robust": "bisquare"}, {"normalize": False}],
                         ids=["robust", "raw-basis"])
def test_fit_options_round_trip(options, tmp_path):
    df = synthetic_dataset(seed=4)
    fs = FitSet.fit_dataset(df, select=False, **options)
    plain = FitSet.fit_dataset(df, select=False)
    for f, g in zip(fs.entries, plain.entries, strict=True):
        assert f.options["robust"] == options.get("robust", "off")
        assert np.isfinite(f.loo_rmse) and np.isfinite(f.rmse)
        if "normalize" in options:
            np.testing.assert_allclose(f.coefficients, g.coefficients, rtol=1e-7,
                                       atol=1e-9 * np.abs(g.coefficients).max())
    fs.to_json(tmp_path / "f.json")
    back = FitSet.from_json(tmp_path / "f.json")
    X = np.array([[4.0, 0.5], [14.0, 6.0]])
    for m in fs.metrics:
        np.testing.assert_array_equal(back.predict_interval(m, 0.05, X)[1],
                                      fs.predict_interval(m, 0.05, X)[1])


def test_landing_pitch_is_fitted_on_the_landings_on_wheels_only():
    """A tumble's first ground contact is no landing: its angle must not move the surface."""
    df = load("paper")
    tumbles = (df["status"] == "ok") & ~df["lands_on_wheels"].astype(bool) \
        & np.isfinite(df["landing_pitch_deg"])
    assert tumbles.sum() >= 10  # the paper campaign has them
    wild = df.copy()
    wild.loc[tumbles, "landing_pitch_deg"] = np.where(np.arange(tumbles.sum()) % 2, 179.0, -179.0)
    a, b = FitSet.fit_dataset(df), FitSet.fit_dataset(wild)
    X = np.column_stack([np.linspace(3, 15, 7), np.linspace(0.4, 6.4, 7)])
    for h in a.ho_levels_m:
        np.testing.assert_array_equal(a.predict("landing_pitch_deg", h, X),
                                      b.predict("landing_pitch_deg", h, X))
    # and the landings on wheels do move it
    moved = df.copy()
    on_wheels = (df["status"] == "ok") & df["lands_on_wheels"].astype(bool)
    moved.loc[on_wheels, "landing_pitch_deg"] += 10.0
    c = FitSet.fit_dataset(moved)
    h = a.ho_levels_m[0]
    np.testing.assert_allclose(c.predict("landing_pitch_deg", h, X),
                               a.predict("landing_pitch_deg", h, X) + 10.0, rtol=0, atol=1e-6)
