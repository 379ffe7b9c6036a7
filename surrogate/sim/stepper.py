"""The stepper: one crossing trial in a private pybullet DIRECT client.

Each step reads the left-side joint states in one call
(:mod:`~surrogate.sim.kinematics`), computes the step size, the contact forces
(equation 1 with Adams friction, implicit), the suspension forces and the
generalised joint forces (J^T F) in one compiled call
(:mod:`~surrogate.sim.stepforces`), adds the wheel torque
(:mod:`~surrogate.sim.control`), applies them to all joints in one call,
records the sample and steps; :mod:`~surrogate.sim.events` says when the run
is over. Left and right wheels are mirror images and get the same forces.
Gravity is pybullet's. The recorded trajectory is a plain array
(:mod:`~surrogate.sim.trajectory`); metrics are computed from it by
:mod:`surrogate.sim.metrics`.
"""

from __future__ import annotations

import math
from itertools import chain

import numpy as np

from surrogate._pybullet import pybullet as p
from surrogate.sim.config import GRAVITY_M_S2, SimConfig
from surrogate.sim.contact import ContactLaw
from surrogate.sim.control import SpeedController
from surrogate.sim.events import CrossingEvents
from surrogate.sim.forces import REDUCED_MAP, Suspension, reduced_inverse_mass
from surrogate.sim.kinematics import read_state, wheel_centres
from surrogate.sim.model import (
    JOINTS,
    N_JOINTS,
    READ_JOINTS,
    VehicleGeometry,
    build_terrain,
    build_vehicle,
)
from surrogate.sim.stepforces import StepMemory, step_forces
from surrogate.sim.stepsize import StepPolicy
from surrogate.sim.trajectory import RECORD_FIELDS, Trajectory, Trial

__all__ = ["Trial", "Trajectory", "run_trial", "RECORD_FIELDS"]

def _initial_state(cfg: SimConfig, geom, susp: Suspension, vc: float, start_unloaded: bool):
    v = cfg.vehicle
    qfx0 = susp.initial_long_m()
    w0 = vc / v.wheel_radius_m
    init = {
        "x": (0.0, vc), "z": (v.cog_height_m, 0.0), "pitch": (0.0, 0.0),
        "fl_long": (qfx0, 0.0), "fr_long": (qfx0, 0.0),
        "fl_vert": (geom.front_sag_m, 0.0), "fr_vert": (geom.front_sag_m, 0.0),
        "rl_vert": (geom.rear_sag_m, 0.0), "rr_vert": (geom.rear_sag_m, 0.0),
        "fl_wheel": (0.0, w0), "fr_wheel": (0.0, w0),
        "rl_wheel": (0.0, w0), "rr_wheel": (0.0, w0),
    }
    if start_unloaded:
        drop = max(geom.front_sag_m, geom.rear_sag_m)
        init["z"] = (v.cog_height_m + drop, 0.0)
        for name in ("fl_vert", "fr_vert", "rl_vert", "rr_vert"):
            init[name] = (0.0, 0.0)
    return init


def run_trial(trial: Trial, cfg: SimConfig, *, client: int | None = None,
              keep_client: bool = False, start_unloaded: bool = False,
              controller=None) -> Trajectory:
    """Simulate one crossing and return its recorded trajectory.

    The vehicle starts at vc in static equilibrium (analytic sag and tyre
    penetration, front wheels on their front stops at C_p); with
    ``start_unloaded`` the vertical springs start at their free length and
    the chassis is dropped from there (used to measure the static sag).

    With a ``controller`` (the anticipatory strategy of the paper's section 4)
    the damper starts at ``controller.initial_cav_ns_mm`` (the trial's c_AV is
    ignored) and the run starts far enough back for the detection. When the
    front wheel is ``controller.detection_distance_m`` from the obstacle,
    ``controller.decide(ho_m, vc_m_s)`` is called once with the obstacle height
    and the chassis speed; it returns the commanded c_AV (Ns/mm) and the torque
    policy (a constant torque in N m, or None to hold speed) applied from t1 to
    t2. The damper follows its command with a first-order lag of time constant
    ``controller.damper_time_constant_s``.

    A trial whose state becomes non-finite or whose wheel sinks through the
    terrain ends early with ``status='diverged'``.
    """
    v, sol = cfg.vehicle, cfg.solver
    law = ContactLaw.from_config(cfg.contact)
    geom = VehicleGeometry.from_config(cfg, law)
    own = client is None
    if own:
        client = p.connect(p.DIRECT)
    try:
        p.resetSimulation(physicsClientId=client)
        policy = StepPolicy(sol)
        tick_s = policy.tick_s
        ticks = policy.base
        dt = ticks * tick_s
        p.setPhysicsEngineParameter(fixedTimeStep=dt, numSubSteps=0, physicsClientId=client)
        p.setGravity(0, 0, -GRAVITY_M_S2, physicsClientId=client)
        body = build_vehicle(client, cfg, geom)
        r = v.wheel_radius_m
        vc, h = trial.vc_m_s, trial.ho_m
        run_in_m = vc * cfg.obstacle.run_in_s
        if controller is not None:
            run_in_m = max(run_in_m, controller.detection_distance_m + 0.05)
        x0 = geom.front_attach_x_m + r + run_in_m
        x1 = x0 + cfg.obstacle.depth_m
        build_terrain(client, h, x0, cfg.obstacle.depth_m)
        cav = trial.cav_ns_mm if controller is None else controller.initial_cav_ns_mm
        cav_cmd = cav
        susp = Suspension(v, cav)
        n_ratio = v.wheel_to_cylinder_ratio
        decision = None
        lag_s = 0.0 if controller is None else controller.damper_time_constant_s
        detect_m = -math.inf if controller is None else controller.detection_distance_m
        ctrl = SpeedController(cfg.drive, vc)
        events = CrossingEvents(sol, x0)
        for name, (q0, qd0) in _initial_state(cfg, geom, susp, vc, start_unloaded).items():
            p.resetJointState(body, JOINTS[name], q0, qd0, physicsClientId=client)

        ax_f, az_f = geom.front_attach_x_m, geom.front_attach_z_m
        ax_r, az_r = geom.rear_attach_x_m, geom.rear_attach_z_m
        half_l, half_h = 0.5 * v.chassis_length_m, 0.5 * v.chassis_height_m
        tau_const = trial.tau_nm if controller is None else None
        all_joints = list(range(N_JOINTS))
        torque_mode = p.TORQUE_CONTROL
        get_states, set_forces = p.getJointStates, p.setJointMotorControlArray
        step, set_param, mass_matrix = p.stepSimulation, p.setPhysicsEngineParameter, \
            p.calculateMassMatrix
        cos, sin, isfinite = math.cos, math.sin, math.isfinite
        S = REDUCED_MAP
        rec = []
        append = rec.append
        status, message = "ok", ""
        max_ticks = int(round(sol.max_time_s / tick_s))
        mass_every = sol.mass_matrix_interval_steps * policy.base  # ticks
        sink = 0.5 * r
        n_tick = 0
        last_mass = -10**18
        obstacle_contact = False
        minv2 = None
        unconverged = 0
        geo = (*(float(x) for x in (r, x0, x1, h, half_l, half_h, tick_s, sol.collision_fine_s,
                                    sol.ground_run_up_m, sol.collision_impact_s)),
               int(sol.collision_late_ticks))
        policy_p, law_p, susp_p = policy.params, law.params, susp.params
        mem = StepMemory()
        memory = (mem.ints, mem.floats, mem.dists, mem.feats, mem.J, mem.v0, mem.f)
        gap_s = float(sol.collision_gap_s)
        while n_tick < max_ticks:
            t = n_tick * tick_s
            (X, Z, th, vX, vZ, thd, qfx, qfz, vfx, vfz, wf, qrz, vrz, wr) = read_state(
                get_states(body, READ_JOINTS, physicsClientId=client))
            if not isfinite(X + Z + th + vX + vZ + thd + qfx + qfz + vfx + vfz + wf + qrz
                            + vrz + wr):
                status, message = "diverged", f"non-finite state at t={t:.5f} s"
                break
            ct, st = cos(th), sin(th)
            cfx, cfz, vcfx, vcfz, crx, crz, vcrx, vcrz = wheel_centres(
                X, Z, vX, vZ, thd, ct, st, qfx, qfz, vfx, vfz, qrz, vrz, ax_f, az_f, ax_r, az_r)
            if cfz < r - sink or crz < r - sink or (x0 <= cfx <= x1 and cfz < h + r - sink):
                status, message = "diverged", f"wheel sank through the terrain at t={t:.5f} s"
                break
            # --- the anticipatory controller: decide once at detection, damper lag ---
            if decision is None and x0 - (cfx + r) <= detect_m:
                cav_cmd, tau_const = controller.decide(h, vX)
                decision = {"decision_t_s": t, "cav_command_ns_mm": float(cav_cmd),
                            "tau_command_nm": None if tau_const is None else float(tau_const)}
            if cav != cav_cmd:
                cav = cav_cmd if lag_s <= 0.0 else cav + (cav_cmd - cav) * (
                    1.0 - math.exp(-dt / lag_s))
                susp.set_damping(cav, n_ratio)
            # --- step size and forces (compiled: surrogate.sim.stepforces) ---
            if n_tick - last_mass >= (policy.base if obstacle_contact else mass_every):
                M = mass_matrix(body, [X, Z, th, qfx, qfz, 0.0, qfx, qfz, 0.0, qrz, 0.0, qrz,
                                       0.0], physicsClientId=client)
                minv2 = reduced_inverse_mass(np.fromiter(chain(*M), float, N_JOINTS**2), S)
                last_mass = n_tick
            (new_ticks, front_touch, rear_touch, front_edge, rear_edge, airborne, strike, ok,
             n_fo, n_ro, n_fg, n_rg, n_fe, n_re, q) = step_forces(
                geo, policy_p, law_p, susp_p, susp.c_long, minv2, *memory, t, gap_s,
                events.t2 is not None, X, Z, ct, st, vX, vZ, thd, qfx, qfz, vfx, vfz, wf,
                qrz, vrz, wr, cfx, cfz, vcfx, vcfz, crx, crz, vcrx, vcrz)
            if new_ticks != ticks:
                ticks = new_ticks
                dt = ticks * tick_s
                set_param(fixedTimeStep=dt, physicsClientId=client)
            obstacle_contact = front_touch or rear_touch
            if not ok:
                unconverged += 1
            done = events.update(t, front_touch, rear_touch, n_re > 0.0, crx, airborne, strike,
                                 thd, vZ)
            # --- drive torque (same on four wheels) and suspension ---
            if tau_const is not None and events.t1 is not None and events.t2 is None:
                tau = tau_const
            else:
                tau = ctrl.torque(0.5 * r * (wf + wr), dt)
            q_x, q_z, q_th, q_fl, q_fv, q_fw, q_rv, q_rw = q
            q_fw += tau
            q_rw += tau
            set_forces(body, all_joints, torque_mode,
                       forces=[q_x, q_z, q_th, q_fl, q_fv, q_fw, q_fl, q_fv, q_fw,
                               q_rv, q_rw, q_rv, q_rw], physicsClientId=client)
            if (not done and events.t1 is not None
                    and events.at_rest(t, (vX, vZ, thd, vfx, vfz, vrz), (wf, wr, tau))):
                done = True
            # flags are bools here; the array below makes them 0.0 / 1.0
            append((t, X, Z, th, vX, vZ, thd, qfx, qfz, vfx, vfz, wf, qrz, vrz, wr, tau,
                    n_fo, n_ro, n_fg, n_rg, front_touch, rear_touch, dt,
                    front_edge, rear_edge, n_fe, n_re, airborne, strike, cav))
            if done:
                message = events.stop_reason
                break
            step(physicsClientId=client)
            n_tick += ticks
        else:
            if events.t2 is None:
                message = f"rear axle did not reach the obstacle in {sol.max_time_s:g} s"
        data = np.asarray(rec, dtype=float).reshape(-1, len(RECORD_FIELDS))
        return Trajectory(data=data, trial=trial, config=cfg, x0_m=x0, x1_m=x1,
                          geometry=geom, status=status, message=message,
                          events={"t1_s": events.t1, "t2_contact_s": events.t2_contact,
                                  "t2_s": events.t2, "landing_s": events.landing,
                                  "unconverged_steps": unconverged, **(decision or {})})
    finally:
        if own and not keep_client:
            p.disconnect(physicsClientId=client)
