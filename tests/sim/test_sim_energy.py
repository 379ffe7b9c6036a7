"""Energy conservation of the conservative model: with every damper, friction and
the drive switched off, kinetic + gravitational + spring + contact energy must stay
constant while it sloshes between its parts. This checks the joint-force mapping
(J^T F) of the contact forces, the suspension springs and the terrain geometry."""

import dataclasses

import numpy as np
import pybullet as p
import pytest

from surrogate.sim.config import (
    ContactConfig,
    DriveConfig,
    SimConfig,
    SolverConfig,
    VehicleConfig,
)
from surrogate.sim.contact import ContactLaw
from surrogate.sim.model import build_vehicle
from surrogate.sim.stepper import Trial, run_trial
from surrogate.sim.terrain import contacts

CONSERVATIVE = SimConfig(
    vehicle=VehicleConfig(vertical_damping_ns_mm=0.0, bump_stop_damping_ns_mm=0.0),
    contact=ContactConfig(damping_ns_mm=0.0, mu_static=0.0, mu_dynamic=0.0),
    drive=DriveConfig(speed_kp_nm_s_m=0.0, speed_ki_nm_m=0.0),
    # The free-flight step (4 base steps by default) integrates the undamped bump stops of
    # this model with a drift of 5 % at 1e-4 s (3 % at half the step); a uniform step
    # isolates what this test checks, the force mapping.
    solver=SolverConfig(max_time_s=0.4, flight_step_multiple=1),
)


def _energies(traj, every_s=1e-3):
    cfg = traj.config
    v, g = cfg.vehicle, traj.geometry
    law = ContactLaw.from_config(cfg.contact)
    k = v.suspension_stiffness_n_mm * 1e3
    n = v.wheel_to_cylinder_ratio
    k_long, free = k / n**2, n * v.cylinder_preload_m
    k_stop = v.bump_stop_stiffness_n_mm * 1e3
    r, h = v.wheel_radius_m, traj.trial.ho_m
    client = p.connect(p.DIRECT)
    try:
        body = build_vehicle(client, cfg, g)
        masses = [p.getDynamicsInfo(body, j, physicsClientId=client)[0] for j in range(13)]
        kinetic, potential = [], []
        t = traj["t"]
        for i in np.unique(np.searchsorted(t, np.arange(0.0, t[-1], every_s))):
            X, Z, th, qfx, qfz, qrz = (float(traj[c][i]) for c in
                                       ("x", "z", "theta", "qfx", "qfz", "qrz"))
            q = [X, Z, th, qfx, qfz, 0.0, qfx, qfz, 0.0, qrz, 0.0, qrz, 0.0]
            qd = np.array([traj[c][i] for c in ("vx", "vz", "theta_dot", "vfx", "vfz", "wf",
                                                "vfx", "vfz", "wf", "vrz", "wr", "vrz", "wr")])
            M = np.array(p.calculateMassMatrix(body, q, physicsClientId=client))
            kinetic.append(0.5 * qd @ M @ qd)
            for j in range(13):
                p.resetJointState(body, j, q[j], 0.0, physicsClientId=client)
            links = p.getLinkStates(body, list(range(13)), physicsClientId=client)
            grav = sum(m * 9.81 * ls[0][2] for m, ls in zip(masses, links, strict=True))
            springs = 2 * (0.5 * k * qfz**2 + 0.5 * k * qrz**2 + 0.5 * k_long * (free - qfx) ** 2)
            lim, stroke = v.dxw_limit_m, v.vertical_stroke_m
            over = (max(qfx, 0), max(-lim - qfx, 0), max(-qfz, 0), max(qfz - stroke, 0),
                    max(-qrz, 0), max(qrz - stroke, 0))
            stops = 2 * 0.5 * k_stop * sum(x**2 for x in over)
            tyres = 0.0
            for wheel in (5, 10):
                cx, _, cz = links[wheel][0]
                for _, dist, _, _ in contacts(cx, cz, r, traj.x0_m, traj.x1_m, h):
                    tyres += 2 * law.k * (r - dist) ** (law.e + 1) / (law.e + 1)
            potential.append(grav + springs + stops + tyres)
    finally:
        p.disconnect(client)
    return np.array(kinetic), np.array(potential)


def _total_energy_drift(case, dt):
    cfg = dataclasses.replace(CONSERVATIVE, solver=dataclasses.replace(CONSERVATIVE.solver,
                                                                    time_step_s=dt))
    if case == "drop-on-flat":
        traj = run_trial(Trial(0.0, 2.0, 0.0), cfg, start_unloaded=True)
    else:
        traj = run_trial(Trial(0.25 * 0.0745, 3.0, 0.0), cfg)
        assert traj.events["t1_s"] is not None  # the wheels do hit the obstacle
    kinetic, potential = _energies(traj)
    total = kinetic + potential
    assert np.ptp(potential) > 0.05  # energy really moves between its forms
    return np.ptp(total) / total.mean()


@pytest.mark.parametrize("case", ["drop-on-flat", "step-25pc-wr"])
def test_conservative_model_conserves_energy(case):
    """The drift is small and vanishes with the step (first order, as the
    semi-implicit Euler scheme with explicit springs predicts)."""
    dt = SolverConfig().time_step_s
    coarse, fine = _total_energy_drift(case, dt), _total_energy_drift(case, dt / 2)
    assert coarse < 0.02, coarse
    assert fine < 0.6 * coarse, (coarse, fine)
