"""The drive-bound arithmetic of benchmarks/bench_tip_bound.py."""

import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest

from surrogate.control.motor import MotorLine

_PATH = Path(__file__).resolve().parents[2] / "benchmarks" / "bench_tip_bound.py"
_SPEC = importlib.util.spec_from_file_location("bench_tip_bound", _PATH)
bench = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(bench)

MOTOR = MotorLine(22.48, 243.5, 1.2)


def test_rate_capacity_speed_bound_and_torque_time_bound():
    long = bench.rate_capacity(150.0, 0.002, 0.08, 0.0028, 10.0, MOTOR)
    assert long["up"] == pytest.approx(0.002 / 0.08 * (243.5 - 150.0))
    assert long["down_stop"] == pytest.approx(0.002 / 0.08 * 150.0)
    assert long["down_reverse"] == pytest.approx(0.002 / 0.08 * (150.0 + 243.5))
    short = bench.rate_capacity(150.0, 0.002, 0.08, 0.0028, 0.01, MOTOR)
    dw = 4.0 * 1.2 * 0.01 / 0.0028
    assert short["up"] == pytest.approx(0.002 / 0.08 * dw)
    assert short["down_reverse"] == pytest.approx(0.002 / 0.08 * dw)


def test_rate_capacity_no_headroom_beyond_no_load():
    assert bench.rate_capacity(300.0, 0.002, 0.08, 0.0028, 1.0, MOTOR)["up"] == 0.0


def test_angle_capacity_matches_constant_torque_ramp_while_below_the_line():
    # 20 ms from 0 rad/s: the wheels stay in the current-limited band, so w(t) = k t and
    # the area is k T^2 / 2
    k = 4.0 * 1.2 / 0.0028
    c = bench.angle_capacity(0.0, 0.002, 0.08, 0.0028, 0.02, MOTOR, dt_s=1e-5)
    assert c["up"] == pytest.approx(0.002 / 0.08 * 0.5 * k * 0.02 ** 2, rel=1e-6)
    assert c["down"] == pytest.approx(-c["up"], rel=1e-6)


def test_angle_capacity_saturates_at_the_no_load_speed():
    # long flight from the no-load speed: nothing more nose-up
    c = bench.angle_capacity(243.5, 0.002, 0.08, 0.0028, 1.0, MOTOR)
    assert abs(c["up"]) < 1e-9
    assert c["down"] < 0.0


def test_spin_coefficients_of_the_default_drive():
    from surrogate.sim.config import SimConfig

    cfg = SimConfig()
    a, b = bench.spin_coefficients(cfg.vehicle, cfg.drive)
    d, v = cfg.drive, cfg.vehicle
    assert a == pytest.approx(4 * v.wheel_inertia_kg_m2 + d.gear_direction * d.gear_ratio
                              * d.rotor_inertia_kg_m2)
    assert b == pytest.approx(4 * v.wheel_inertia_kg_m2 + d.reflected_inertia_kg_m2)


def test_bands_close_on_the_last_edge():
    x = np.array([0.0, 25.0, 50.0, 100.0])
    assert bench.in_band(x, 0.0, 25.0, False).tolist() == [True, False, False, False]
    assert bench.in_band(x, 80.0, 100.0, True).tolist() == [False, False, False, True]
    assert bench.band_label(25.0, 50.0, "%r") == "25-50 %r"
    assert math.isfinite(bench.HO_BANDS_PCT[-1][1])
