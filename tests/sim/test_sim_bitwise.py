"""The step loop's trajectories are bitwise those of the reference runs in
``tests/sim/data/trajectories_reference.npz``: nine open-loop trials (hO 25/50/90 % of
the wheel radius x vc 3/9/15 m/s, c_AV 1.6 Ns/mm) and two with the flight law on. The
file holds, per trial, a SHA-256 of the full array, its shape, every ~1/200th row and the
last row, and the event instants. Both step loops: the compiled one
(``surrogate.sim.fastloop``) and the Python one."""

from __future__ import annotations

import hashlib
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from surrogate.sim import SimConfig, fastloop, validate_trial
from surrogate.sim.stepper import run_trial

WR_M = 0.0745
REFERENCE = Path(__file__).parent / "data" / "trajectories_reference.npz"
EVENTS = ("t1_s", "t2_contact_s", "t2_s", "landing_s", "unconverged_steps")


@pytest.fixture(scope="module")
def reference():
    with np.load(REFERENCE) as ref:
        return {k: ref[k] for k in ref.files}


@pytest.mark.parametrize("compiled", [True, False], ids=["compiled", "python"])
@pytest.mark.parametrize("i", range(11))
def test_trajectory_is_bitwise_the_reference(reference, i, compiled, monkeypatch):
    monkeypatch.setattr(fastloop, "COMPILED", compiled)
    h, vc, cav, flight = reference[f"case{i}"]
    cfg = SimConfig()
    if flight:
        cfg = replace(cfg, flight=replace(cfg.flight, enabled=True))
    traj = run_trial(validate_trial(h * WR_M, vc, cav, None, cfg), cfg)
    data = np.ascontiguousarray(traj.data)
    assert data.dtype == np.float64
    assert data.shape == tuple(reference[f"shape{i}"])
    step = max(1, len(data) // 200)
    np.testing.assert_array_equal(data[::step], reference[f"sub{i}"])
    np.testing.assert_array_equal(data[-1], reference[f"last{i}"])
    assert hashlib.sha256(data.tobytes()).digest() == reference[f"sha{i}"].tobytes()
    events = np.array([np.nan if traj.events.get(k) is None else traj.events[k]
                       for k in EVENTS], float)
    np.testing.assert_array_equal(events, reference[f"events{i}"])
