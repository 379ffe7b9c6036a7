"""The compiled step loop (surrogate.sim.fastloop) records bitwise the trajectories and
events of the Python loop, and falls back to the Python loop where it cannot run."""

from __future__ import annotations

import logging
from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest

from surrogate.control.flight import FlightLaw
from surrogate.control.lookup import Decision
from surrogate.control.motor import MotorLine
from surrogate.control.speed import SpeedController
from surrogate.control.vehicle import ControllerSpec, OpenLoopController, TableController
from surrogate.sim import SimConfig, _b3, fastloop, validate_trial
from surrogate.sim._b3calls import bullet_api
from surrogate.sim.drivetrain import Drivetrain
from surrogate.sim.stepper import run_trial

WR_M = 0.0745


def _flight_cfg():
    cfg = SimConfig()
    return replace(cfg, flight=replace(cfg.flight, enabled=True))


def _table(cfg, vc, flight):
    look = SimpleNamespace(decide=lambda v, h: Decision(0.8, 0.6))
    law = FlightLaw(cfg.flight.params(), Drivetrain(cfg).motor) if flight else None
    return TableController(ControllerSpec("ab", "python"), look, cfg.drive, vc, WR_M,
                           flight_law=law)


# (name, hO / wr, vc, c_AV, tau, config, controller factory or None)
CASES = [
    ("hold speed", 0.5, 9.0, 1.6, None, SimConfig, None),
    ("constant torque", 0.5, 6.0, 1.6, 0.8, SimConfig, None),
    ("stall", 1.0, 12.0, 3.2, None, SimConfig, None),
    ("tip-over", 1.0, 15.0, 0.4, None, SimConfig, None),
    ("flight law", 0.5, 12.0, 1.6, None, _flight_cfg, None),
    ("table and flight law", 0.8, 9.0, 1.6, None, SimConfig, lambda cfg, vc: _table(cfg, vc,
                                                                                     True)),
    ("cut at max_time_s", 0.5, 9.0, 1.6, None, lambda: _short_cfg(0.05), None),
]


def _short_cfg(max_time_s):
    cfg = SimConfig()
    return replace(cfg, solver=replace(cfg.solver, max_time_s=max_time_s))


def _run(case, compiled, monkeypatch):
    _, h, vc, cav, tau, make_cfg, make_ctrl = case
    cfg = make_cfg()
    trial = validate_trial(h * WR_M, vc, cav, tau, cfg)
    ctrl = None if make_ctrl is None else make_ctrl(cfg, vc)
    calls = []
    inner = fastloop.run_steps

    def counted(*args):
        calls.append(1)
        return inner(*args)

    monkeypatch.setattr(fastloop, "COMPILED", compiled)
    monkeypatch.setattr(fastloop, "run_steps", counted)
    return run_trial(trial, cfg, controller=ctrl), len(calls)


@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
def test_compiled_loop_is_bitwise_the_python_loop(case, monkeypatch):
    if bullet_api() is None:
        pytest.skip("pybullet's C API is not usable here")
    fast, n_fast = _run(case, True, monkeypatch)
    slow, n_slow = _run(case, False, monkeypatch)
    assert n_slow == 0 and n_fast > 0
    assert fast.data.shape == slow.data.shape
    assert np.array_equal(fast.data, slow.data)
    assert fast.events == slow.events
    assert (fast.status, fast.message) == (slow.status, slow.message)


def test_the_cases_cover_what_they_are_named_for(monkeypatch):
    got = {c[0]: _run(c, True, monkeypatch)[0] for c in CASES if c[0] in ("stall", "tip-over")}
    assert "at rest" in got["stall"].message
    assert "struck" in got["tip-over"].message


def test_a_custom_torque_runs_in_python(monkeypatch):
    cfg = SimConfig()
    trial = validate_trial(0.5 * WR_M, 6.0, 1.6, None, cfg)
    ctrl = OpenLoopController(trial, cfg.drive, WR_M)
    pi = SpeedController(cfg.drive, 6.0, None, WR_M)
    ctrl.wheel_torque = lambda t, climbing, rim, dt: pi.wheel_torque(t, climbing, rim, dt)
    traj, calls = _run(("custom", 0.5, 6.0, 1.6, None, SimConfig, lambda c, v: ctrl), True,
                       monkeypatch)
    assert calls == 0 and traj.status == "ok"


def test_without_the_c_api_the_loop_runs_in_python(monkeypatch, caplog):
    monkeypatch.setattr(_b3, "_state", {})
    monkeypatch.setattr(_b3, "_elf_symbols", lambda path, names: {})
    with caplog.at_level(logging.INFO, logger="surrogate.sim._b3calls"):
        traj, calls = _run(CASES[0], True, monkeypatch)
    assert calls == 0 and traj.status == "ok"
    assert "step loop in Python" in caplog.text and "symbol table" in caplog.text


def test_a_file_without_a_symbol_table_has_no_symbols(tmp_path):
    path = tmp_path / "not-elf"
    path.write_bytes(b"#!/bin/sh\n")
    assert _b3._elf_symbols(str(path), ("sPhysicsClients1",)) == {}


def test_the_handle_table_is_pybullets():
    if bullet_api() is None:
        pytest.skip("pybullet's C API is not usable here")
    from surrogate._pybullet import pybullet as p

    client = p.connect(p.DIRECT)
    try:
        assert _b3.client_handle(client) != 0
    finally:
        p.disconnect(physicsClientId=client)
    assert _b3.client_handle(client) == 0
    assert _b3.client_handle(-1) == 0


@pytest.mark.parametrize("climb", [None, 0.5, -2.0])
def test_the_compiled_speed_loop_is_the_controllers(climb):
    cfg = SimConfig()
    drive = replace(cfg.drive, brake_torque_limit_nm=0.9)
    ref, scene = SpeedController(drive, 9.0, climb, WR_M), SimpleNamespace(
        drive=Drivetrain(cfg), policy=SimpleNamespace(tick_s=1e-5), geo=(WR_M,))
    loop = fastloop.FastLoop(np.zeros(13, dtype=np.int64), 1, 0, ref, scene, [0] * 13,
                             (), (None,) * 5, (0, 0, 0, 0, 0, 0))
    sp = loop.sp
    sp[fastloop._HAS_CLIMB], sp[fastloop._CLIMB] = (0.0, 0.0) if climb is None else (1, climb)
    rng = np.random.default_rng(3)
    for rim in np.concatenate((rng.uniform(-40.0, 40.0, 400), [0.0, 9.0, 18.0, -18.0])):
        for climbing in (False, True):
            want = ref.wheel_torque(0.0, climbing, float(rim), 1e-4)
            got = fastloop._speed_torque(sp, climbing, float(rim), 1e-4)
            assert got == want and sp[fastloop._INTEG] == ref.integ


def test_the_compiled_clip_is_the_motor_lines():
    m = MotorLine(6.0, 242.0, 1.2, 0.8)
    rng = np.random.default_rng(4)
    for tau, w in zip(rng.uniform(-3, 3, 500), rng.uniform(-600, 600, 500), strict=True):
        got = fastloop._clip(m.tau0, m.inv_w0, m.lim, m.brake, float(tau), float(w))
        assert got == m.clip(float(tau), float(w))


def test_a_failing_c_api_check_runs_in_python(monkeypatch, caplog):
    def broken():
        raise OSError("no such module")

    monkeypatch.setattr(_b3, "_state", {})
    monkeypatch.setattr(_b3, "locate", broken)
    with caplog.at_level(logging.INFO, logger="surrogate.sim._b3calls"):
        traj, calls = _run(CASES[0], True, monkeypatch)
    assert calls == 0 and traj.status == "ok"
    assert "C API check failed (OSError: no such module)" in caplog.text


def test_the_long_stall_grows_the_record_and_the_short_run_is_cut(monkeypatch):
    by_name = {c[0]: c for c in CASES}
    stall, _ = _run(by_name["stall"], True, monkeypatch)
    short, _ = _run(by_name["cut at max_time_s"], True, monkeypatch)
    assert len(stall.data) > 4096  # beyond the first record buffer
    assert short.data[-1, 0] < 0.05 and "did not reach" in short.message
