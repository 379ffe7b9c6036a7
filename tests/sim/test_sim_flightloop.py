"""The flight law in the step loop: its config, its ticks, the hold, and today's runs unchanged."""

import csv
import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from surrogate.control.flight import FlightLaw, FlightLawParams
from surrogate.control.motor import MotorLine
from surrogate.control.vehicle import OpenLoopController
from surrogate.doe.dataset import format_row
from surrogate.errors import InputError
from surrogate.sim import SimConfig, simulate_row
from surrogate.sim.config import SolverConfig
from surrogate.sim.flightconfig import FlightConfig
from surrogate.sim.stepper import Trial, run_trial

REPO = Path(__file__).resolve().parents[2]
WR = 0.0745


def test_flight_config_mirrors_the_law_parameters():
    cfg = FlightConfig()
    assert cfg.enabled is False
    assert cfg.params() == FlightLawParams()
    names = {f.name for f in dataclasses.fields(FlightLawParams)}
    assert {f.name for f in dataclasses.fields(FlightConfig)} == names | {"enabled"}
    sim = SimConfig.from_dict({"flight": {"enabled": True, "kp_nm_rad": 2.0},
                               "imu": {"latency_s": 0.002, "seed": 3}})
    assert sim.flight.params().kp_nm_rad == 2.0 and sim.imu.seed == 3


@pytest.mark.parametrize(("table", "message"), [
    ({"flight": {"debounce_s": -1.0}}, r"flight\.debounce_s must be in \[0, 1\], got -1"),
    ({"flight": {"enabled": 1}}, r"flight\.enabled must be true or false, got 1"),
    ({"flight": {"kp": 1.0}}, r"unknown key 'flight\.kp'"),
    ({"flight": {"enabled": True, "control_period_s": 0.0012345}},
     r"flight\.control_period_s must give a period that is a whole number of simulator "
     r"ticks"),
], ids=["range", "type", "unknown", "off-grid"])
def test_bad_flight_values_are_one_line_errors(table, message):
    with pytest.raises(InputError, match=message):
        SimConfig.from_dict(table)


def test_the_law_off_reproduces_a_committed_row_cell_for_cell():
    """data/paper.csv was produced before the flight law existed: its row comes back."""
    with (REPO / "data" / "paper.csv").open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    fast = [r for r in rows if float(r["vc_m_s"]) >= 12.0 and r["tipped_over"] == "False"]
    for old in (rows[0], fast[0] if fast else rows[-1]):
        trial = {k: float(old[k]) for k in ("ho_m", "vc_m_s", "cav_ns_mm")}
        fresh = simulate_row(trial)
        assert fresh["flight_active_s"] == 0.0
        cells = dict(zip(fresh, format_row(fresh), strict=True))
        stale = {k: (v, cells[k]) for k, v in old.items() if cells[k] != v}
        assert not stale


class _Law:
    """A stand-in law: active from its ``on``-th to its ``off``-th call, torque = calls/100."""

    def __init__(self, on=10, off=10**9, period_s=1e-3):
        self.params = FlightLawParams(control_period_s=period_s)
        self.on, self.off, self.calls = on, off, 0

    def reset(self):
        self.calls = 0

    def step(self, *reading):
        assert len(reading) == 6 and all(math.isfinite(x) for x in reading)
        self.calls += 1
        return self.on <= self.calls < self.off, 0.01 * self.calls


class _Open(OpenLoopController):
    """The open-loop controller, recording the times its torque is asked for."""

    def __init__(self, trial, cfg, law):
        super().__init__(trial, cfg.drive, WR, flight_law=law)
        inner, self.asked = self.wheel_torque, []

        def ask(t, climbing, rim, dt):
            self.asked.append(t)
            return inner(t, climbing, rim, dt)

        self.wheel_torque = ask


@pytest.fixture(scope="module")
def held():
    # flight steps of 2 ms: longer than the control period
    cfg = SimConfig(solver=SolverConfig(flight_step_multiple=20))
    trial = Trial(0.5 * WR, 12.0, 1.6)
    law = _Law(on=20, off=60)
    ctrl = _Open(trial, cfg, law)
    return cfg, law, ctrl, run_trial(trial, cfg, controller=ctrl)


def test_every_control_instant_is_a_step_boundary(held):
    cfg, law, _, traj = held
    tick = cfg.solver.time_step_s / cfg.solver.impact_substeps
    ticks = np.rint(traj["t"] / tick).astype(np.int64)
    per = 200  # 1 ms in 5 us ticks
    assert np.all(traj["dt"] <= 1e-3 + 1e-12)
    assert law.calls == ticks[-1] // per + 1  # one call per instant crossed, from t = 0
    assert np.all(np.isin(np.arange(0, ticks[-1] + 1, per), ticks))


def test_the_command_is_held_and_replaces_the_controller(held):
    cfg, law, ctrl, traj = held
    t, act, tau = traj["t"], traj["flight_active"] > 0.5, traj["tau_front"]
    # active from the 20th call (t = 19 ms) to before the 60th (t = 59 ms)
    assert t[act][0] == pytest.approx(0.019) and t[act][-1] < 0.059 <= t[~act & (t > 0.02)][0]
    assert traj["dt"][act].sum() == pytest.approx(0.040)
    k = np.floor(t[act] / 1e-3 + 1e-9)
    from surrogate.control.motor import MotorLine

    line = MotorLine.from_drive(cfg.drive)
    expect = [line.clip(0.01 * (kk + 1), w) for kk, w in zip(k, traj["wf"][act], strict=True)]
    assert np.allclose(tau[act], expect, atol=1e-12)
    asked = np.asarray(ctrl.asked)
    assert not np.any((asked >= 0.019 - 1e-9) & (asked < t[act][-1] + 1e-9))
    assert np.isin(t[~act], asked).all()


def test_run_trial_builds_the_law_of_the_config():
    cfg = SimConfig(flight=FlightConfig(enabled=True),
                    solver=SolverConfig(max_time_s=0.05))
    trial = Trial(0.5 * WR, 9.0, 1.6)
    traj = run_trial(trial, cfg)
    tick = cfg.solver.time_step_s / cfg.solver.impact_substeps
    ticks = np.rint(traj["t"] / tick).astype(np.int64)
    assert np.all(np.isin(np.arange(0, ticks[-1] + 1, 200), ticks))
    assert isinstance(FlightLaw(cfg.flight.params(), MotorLine.from_drive(cfg.drive)), FlightLaw)
    # the controller's own law wins over the config's
    never = _Law(on=10**9)
    traj = run_trial(trial, cfg, controller=OpenLoopController(trial, cfg.drive, WR,
                                                                flight_law=never))
    last = int(round(traj["t"][-1] / tick))
    assert never.calls == last // 200 + 1 and not np.any(traj["flight_active"] > 0.5)
