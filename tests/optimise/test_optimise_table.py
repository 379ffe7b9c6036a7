"""Tables: methods, fallbacks, errors, torque bounds, smoothing, conic cells."""

import math

import numpy as np
import pytest
from optimise_fakefits import random_fits

from surrogate._typedconfig import replace
from surrogate.crossing_table import TABLE_COLUMNS
from surrogate.errors import InputError
from surrogate.optimise import (
    OptimiseConfig,
    PolynomialFits,
    demo_fits,
    optimise_table,
    read_table,
    torque_bounds,
)
from surrogate.optimise.config import GridConfig, TorqueConfig
from surrogate.optimise.methods import WeightedSum, objective_ranges, solve
from surrogate.optimise.table import cell_problems

SMALL = GridConfig(vc_m_s=(3.0, 6.0, 9.0, 12.0, 15.0), ho_pct_wr=(25.0, 50.0, 80.0, 100.0))


def cfg_with(**sections):
    cfg = OptimiseConfig(grid=SMALL)
    for name, changes in sections.items():
        cfg = replace(cfg, **{name: replace(getattr(cfg, name), **changes)})
    return cfg


def _no_nan(table):
    num = table.frame.select_dtypes("number").to_numpy()
    assert np.all(np.isfinite(num))
    assert list(table.frame.columns)[:len(TABLE_COLUMNS)] == list(TABLE_COLUMNS)


@pytest.mark.parametrize("method", ["weighted_sum", "asf", "knee", "lexicographic", "epsilon"])
@pytest.mark.parametrize("torque", [False, True], ids=["rule", "tau-aware"])
def test_every_method_gives_a_full_finite_table(method, torque):
    cfg = cfg_with(method={"name": method, "epsilon_points": 4})
    table = optimise_table(demo_fits(torque_factor=torque), cfg)
    _no_nan(table)
    assert table.grid("cav_ns_mm").shape == (5, 4)
    f = table.frame
    assert (f["cav_ns_mm"] >= 0.4 - 1e-12).all() and (f["cav_ns_mm"] <= 6.4 + 1e-12).all()
    if torque:
        assert (f["tau_nm"] >= f["tau_min_nm"] - 1e-12).all()
        assert (f["tau_nm"] <= f["tau_max_nm"] + 1e-12).all()
    else:  # hold-speed everywhere: no τ chosen
        assert (f["torque_policy"] == "hold-speed").all() and (f["tau_nm"] == 0.0).all()
    ok = f["feasible"]
    assert (f.loc[ok, "dxw_max_m"] <= f.loc[ok, "dxw_limit_m"] * (1 + 1e-9)).all()
    assert set(f["tau_source"]) <= {"hold-speed", "optimised", "fallback"}
    assert table.meta["tau_source"] == ("optimised" if torque else "hold-speed")


def test_without_torque_factor_every_cell_holds_the_speed_and_the_table_says_so():
    table = optimise_table(demo_fits(), cfg_with())
    f = table.frame
    assert (f["torque_policy"] == "hold-speed").all()
    assert (f["tau_source"] == "hold-speed").all()
    assert table.meta["tau_source"] == "hold-speed" and table.meta["tau_rule"] is None
    assert "hold-speed" in table.meta["hold_speed"]
    assert table.meta["fallback"]["torque_policy"] == "hold-speed"
    # no τ by rule: the torque of no crossing, applied nowhere
    assert (f["tau_nm"] == table.meta["fallback"]["tau_nm"]).all()
    from surrogate.crossing_table import policy_codes

    assert (policy_codes(table) == 0).all()


def test_infeasible_cell_gets_fallback_and_reason():
    cfg = cfg_with(constraint={"dxw_limit_m": 0.012})  # far below the travel at speed
    table = optimise_table(demo_fits(), cfg)
    _no_nan(table)
    f = table.frame
    bad = ~f["feasible"]
    assert bad.any() and (~bad).any()
    assert (f.loc[bad, "cav_ns_mm"] == 6.4).all()  # maximum damping
    assert f.loc[bad, "reason"].str.startswith("dxw:").all()
    assert (f.loc[~bad, "reason"] == "").all()


def test_least_travel_fallback():
    cfg = cfg_with(constraint={"dxw_limit_m": 0.001}, fallback={"cav": "least_travel"})
    table = optimise_table(demo_fits(), cfg)
    assert not table.frame["feasible"].any()
    cells = cell_problems(demo_fits(), cfg)
    for i, row in enumerate(cells):
        for j, p in enumerate(row):
            cav = np.linspace(0.4, 6.4, 20001)
            best = p.metrics(cav, 0.0)["dxw_max_m"].min()
            assert table.grid("dxw_max_m")[i, j] <= best + 1e-12


def test_torque_infeasible_cells_flagged():
    cfg = cfg_with(torque={"motor_limit_nm": 0.3})
    # hold-speed applies no τ: the quasi-static τ bounds are reported, not imposed
    hold = optimise_table(demo_fits(), cfg).frame
    assert not hold["reason"].str.contains("tau:").any()
    table = optimise_table(demo_fits(torque_factor=True), cfg)
    f = table.frame
    bad = f["reason"].str.contains("tau:")
    assert bad.any()
    assert not f.loc[bad, "feasible"].any()
    assert (f.loc[bad, "tau_source"] == "fallback").all()
    assert np.allclose(f.loc[bad, "tau_nm"], f.loc[bad, "tau_max_nm"])
    _no_nan(table)


def test_margin_makes_the_table_more_conservative():
    fits = demo_fits(residual_sd=True)
    plain = optimise_table(fits, cfg_with())
    safe = optimise_table(fits, cfg_with(constraint={"margin": "prediction", "level": 0.95}))
    assert (safe.frame["dxw_margin_m"] > 0).all()
    ok = safe.frame["feasible"].to_numpy()
    upper = safe.frame["dxw_max_m"] + safe.frame["dxw_margin_m"]
    assert (upper[ok] <= safe.frame["dxw_limit_m"][ok] * (1 + 1e-9)).all()
    assert ok.sum() <= plain.frame["feasible"].sum()


def test_margin_without_intervals_is_a_one_line_error():
    with pytest.raises(InputError, match="margin = 'none'"):
        optimise_table(demo_fits(residual_sd=False), cfg_with(constraint={"margin": "prediction"}))


def test_margin_with_fake_fitset_intervals():
    table = optimise_table(random_fits(3), cfg_with(constraint={"margin": "prediction"}))
    _no_nan(table)
    assert (table.frame["dxw_margin_m"] > 0).all()


@pytest.mark.parametrize(
    "sections, match",
    [
        ({"method": {"weights": (1.0, -1.0, 1.0)}}, "weights must be in"),
        ({"method": {"weights": (0.0, 0.0, 0.0)}}, "at least one positive"),
        ({"grid": {"vc_m_s": (3.0, 9.0, 6.0)}}, "strictly increasing"),
        ({"grid": {"ho_pct_wr": (50.0, 50.0)}}, "strictly increasing"),
        ({"grid": {"ho_pct_wr": (10.0, 50.0)}}, "within the fitted heights"),
        ({"grid": {"vc_m_s": (1.0, 9.0)}}, "within the fits' speed range"),
        ({"damper": {"cav_min_ns_mm": 0.1}}, "damper range"),
        ({"damper": {"cav_min_ns_mm": 3.0, "cav_max_ns_mm": 2.0}}, "greater than"),
    ],
    ids=["negative-weight", "zero-weights", "vc-order", "ho-dup", "ho-range", "vc-range",
         "cav-range", "cav-order"],
)
def test_bad_input_is_one_line(sections, match):
    with pytest.raises(InputError, match=match) as e:
        cfg = OptimiseConfig()
        for name, changes in sections.items():
            cfg = replace(cfg, **{name: replace(getattr(cfg, name), **changes)})
        optimise_table(demo_fits(), cfg)
    assert "\n" not in str(e.value)


def test_unknown_config_key_is_named(tmp_path):
    from surrogate.optimise import load_optimise_config

    p = tmp_path / "c.toml"
    p.write_text("[method]\nweigths = [1, 1, 1]\n")
    with pytest.raises(InputError, match="did you mean 'method.weights'"):
        load_optimise_config(p)


@pytest.mark.parametrize("missing", ["delta_ec_j", "pitch_rate_t2_rad_s", "cdwo_s", "dxw_max_m"])
def test_fits_missing_a_metric(missing):
    d = demo_fits().to_dict()
    del d["models"][missing]
    with pytest.raises(InputError, match=f"missing the '{missing}' model"):
        optimise_table(PolynomialFits.from_dict(d), cfg_with())


def test_nothing_feasible_anywhere_is_still_a_finite_table():
    table = optimise_table(demo_fits(), cfg_with(constraint={"dxw_limit_m": 1e-6}))
    _no_nan(table)
    assert not table.frame["feasible"].any()


def test_torque_bounds_satisfy_the_climbing_and_slip_equations():
    r = 0.0745
    cfg = TorqueConfig(motor_limit_nm=100.0)
    W = cfg.vehicle_mass_kg * cfg.gravity_m_s2 / 4
    for frac in (0.1, 0.25, 0.5, 0.8, 0.95):
        h = frac * r
        b = torque_bounds(h, cfg, r)
        c = (r - h) / r
        s = math.sqrt(1 - c * c)
        P = min(b.tau_min_nm / r, W)
        assert b.tau_min_nm == pytest.approx(r * (W * s - P * c), rel=1e-12)
        P = min(b.tau_max_nm / r, W)
        assert b.tau_max_nm == pytest.approx(r * (W * c + P * s), rel=1e-12)  # mu = 1
    # a lone wheel (no push) climbs up to h = (1 - cos 45 deg) r with mu = 1
    assert 1 - math.cos(math.pi / 4) == pytest.approx(0.2929, abs=1e-4)


def test_torque_bounds_from_config_and_above_axle():
    r = 0.0745
    b = torque_bounds(0.05, TorqueConfig(tau_min_nm=0.2, tau_max_nm=0.9), r)
    assert (b.tau_min_nm, b.tau_max_nm, b.source, b.feasible) == (0.2, 0.9, "config", True)
    b = torque_bounds(1.2 * r, TorqueConfig(), r)
    assert not b.feasible and "above the wheel axle" in b.reason
    assert math.isfinite(b.tau_min_nm) and math.isfinite(b.tau_max_nm)


def test_torque_defaults_match_the_simulator():
    sim = pytest.importorskip("surrogate.sim.config")
    s = sim.SimConfig()
    t = TorqueConfig()
    assert t.vehicle_mass_kg == pytest.approx(s.vehicle.total_mass_kg)
    assert t.motor_limit_nm == s.drive.motor_torque_limit_nm
    assert t.mu == s.contact.mu_static
    assert GridConfig().wheel_radius_m == s.vehicle.wheel_radius_m


def test_table_round_trips_through_csv(tmp_path):
    table = optimise_table(demo_fits(), cfg_with())
    path, meta = table.to_csv(tmp_path / "t.csv")
    back = read_table(path)
    assert np.array_equal(back.grid("cav_ns_mm"), table.grid("cav_ns_mm"))
    assert np.array_equal(back.grid("feasible"), table.grid("feasible"))
    assert back.meta["fits_sha256"] == demo_fits().digest()
    assert back.meta["table_sha256"] == back.meta["table_sha256_read"]


def test_deterministic():
    a = optimise_table(demo_fits(torque_factor=True), cfg_with())
    b = optimise_table(demo_fits(torque_factor=True), cfg_with())
    assert a.csv_text() == b.csv_text()


def test_any_strictly_increasing_breakpoints():
    cfg = OptimiseConfig(grid=GridConfig(vc_m_s=(3.0, 3.01, 7.7, 15.0),
                                         ho_m=(0.0187, 0.02, 0.0745)))
    table = optimise_table(demo_fits(), cfg)
    assert table.grid("cav_ns_mm").shape == (4, 3)


def test_table_normalisation():
    table = optimise_table(demo_fits(), cfg_with(method={"normalise": "table"}))
    _no_nan(table)


def test_smoothing_meets_rate_limits_and_reports_cost():
    cfg = cfg_with(smooth={"enabled": True, "cav_step_vc_ns_mm": 0.5, "cav_step_ho_ns_mm": 0.8,
                           "tau_step_ho_nm": 0.05})
    base = optimise_table(demo_fits(), cfg_with())
    table = optimise_table(demo_fits(), cfg)
    c = table.grid("cav_ns_mm")
    assert np.abs(np.diff(c, axis=0)).max() <= 0.5 + 1e-6
    assert np.abs(np.diff(c, axis=1)).max() <= 0.8 + 1e-6
    assert np.abs(np.diff(table.grid("tau_nm"), axis=1)).max() <= 0.05 + 1e-6
    rep = table.meta["smoothing"]
    assert rep["cav_status"] == "optimal"
    assert rep["objective_given_up_total"] >= -1e-9
    given = table.grid("score") - base.grid("score")
    assert rep["objective_given_up_total"] == pytest.approx(given.sum(), abs=1e-6)
    ok = table.frame["feasible"]
    assert (table.frame.loc[ok, "dxw_max_m"] <= table.frame.loc[ok, "dxw_limit_m"] * (1 + 1e-9)
            ).all()
    _no_nan(table)


def test_smoothing_without_limits_changes_nothing():
    base = optimise_table(demo_fits(), cfg_with())
    table = optimise_table(demo_fits(), cfg_with(smooth={"enabled": True}))
    assert np.allclose(table.grid("cav_ns_mm"), base.grid("cav_ns_mm"))
    assert table.meta["smoothing"]["objective_given_up_max"] == pytest.approx(0, abs=1e-12)


def test_too_tight_rate_limit_is_one_line():
    cfg = cfg_with(smooth={"enabled": True, "cav_step_vc_ns_mm": 1e-4, "cav_step_ho_ns_mm": 1e-4},
                   constraint={"dxw_limit_m": 0.02})
    with pytest.raises(InputError, match="raise the limits"):
        optimise_table(demo_fits(), cfg)


def test_smoothing_tau_aware():
    cfg = cfg_with(smooth={"enabled": True, "cav_step_vc_ns_mm": 1.0, "tau_step_vc_nm": 0.1})
    table = optimise_table(demo_fits(torque_factor=True), cfg)
    assert np.abs(np.diff(table.grid("tau_nm"), axis=0)).max() <= 0.1 + 1e-6
    _no_nan(table)


def test_conic_cells_agree_with_exact():
    cfg = OptimiseConfig()
    conic = replace(cfg, solver=replace(cfg.solver, cell_solver="conic"))
    a = optimise_table(demo_fits(), cfg)
    b = optimise_table(demo_fits(), conic)
    assert b.meta["n_cells_conic"] > 0
    assert np.all(b.grid("score") <= a.grid("score") + 1e-9)
    assert np.allclose(b.grid("cav_ns_mm"), a.grid("cav_ns_mm"), atol=1e-6)


def test_conic_convexity_check_refuses_a_concave_term():
    from surrogate.optimise.conic import convex_terms

    assert convex_terms(np.array([[0.0, 0.0, -1.0]]), -1.0, 1.0) is None
    A, B, L0, L1 = convex_terms(np.array([[1.0, 0.5, 2.0, 0.3]]), -1.0, 1.0)
    u = np.linspace(0, 1, 11)
    t = -1 + 2 * u
    q = 1.0 + 0.5 * t + 2.0 * t**2 + 0.3 * t**3
    assert np.allclose(A[0] * u**3 + B[0] * (1 - u) ** 3 + L0[0] + L1[0] * u, q)


def test_solution_reports_binding_constraints():
    cells = cell_problems(demo_fits(), OptimiseConfig(), vc=[15.0], ho=[0.0745 * 0.9])
    p = cells[0][0]
    S = p.feasible_set()
    sol = solve(p, WeightedSum((1.0, 0.0, 0.0)), objective_ranges(p, S), S)
    assert "dxw" in sol.binding  # lower damping is better for dEc, so travel binds
