"""The stepper: one crossing trial in a pybullet DIRECT client.

Each step reads the left-side joint states in one call
(:mod:`~surrogate.sim.kinematics`), computes the step size, the contact forces
(equation 1 with Adams friction, implicit), the suspension forces and the
generalised joint forces (J^T F) in one compiled call
(:mod:`~surrogate.sim.stepforces`), adds the wheel torque
(:meth:`~surrogate.control.VehicleController.wheel_torque`), applies them to all joints in one call,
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
from surrogate.control.flight import FlightLaw
from surrogate.control.vehicle import OpenLoopController, VehicleController
from surrogate.sim import clients
from surrogate.sim._jit import opt_level
from surrogate.sim.config import GRAVITY_M_S2, SimConfig
from surrogate.sim.contact import ContactLaw
from surrogate.sim.drivetrain import Drivetrain
from surrogate.sim.events import CrossingEvents
from surrogate.sim.fastloop import STAGE_DONE, STAGE_READ, fast_loop
from surrogate.sim.flightloop import FlightHook, NoFlight
from surrogate.sim.forces import REDUCED_MAP, Suspension, reduced_inverse_mass
from surrogate.sim.model import (
    JOINTS,
    N_JOINTS,
    READ_JOINTS,
    VehicleGeometry,
    build_vehicle,
)
from surrogate.sim.stepforces import (
    STEP_CONSTANTS,
    STEP_DECIDE,
    STEP_NONFINITE,
    STEP_OK,
    STEP_STRIKE,
    StepMemory,
    step_kernel,
)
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


class _Scene:
    """The vehicle of one trial, and the constants its step loop reads."""

    def __init__(self, trial: Trial, cfg: SimConfig, client: int, controller,
                 start_unloaded: bool):
        v, sol = cfg.vehicle, cfg.solver
        self.law = law = ContactLaw.from_config(cfg.contact)
        self.geom = geom = VehicleGeometry.from_config(cfg, law)
        p.resetSimulation(physicsClientId=client)
        self.policy = policy = StepPolicy(sol)
        p.setPhysicsEngineParameter(fixedTimeStep=policy.base * policy.tick_s, numSubSteps=0,
                                    physicsClientId=client)
        p.setGravity(0, 0, -GRAVITY_M_S2, physicsClientId=client)
        self.body = build_vehicle(client, cfg, geom, visuals=False)
        self.drive = Drivetrain(cfg)
        self.clip = self.drive.motor.clip
        r = v.wheel_radius_m
        vc, h = trial.vc_m_s, trial.ho_m
        run_in_m = max(vc * cfg.obstacle.run_in_s, controller.detection_distance_m + 0.05)
        self.x0 = x0 = geom.front_attach_x_m + r + run_in_m
        self.x1 = x1 = x0 + cfg.obstacle.depth_m
        # no terrain bodies: contact is analytic, and the renderer builds its own
        # (surrogate.sim.plots) from the trajectory
        self.susp = susp = Suspension(v, controller.initial_cav_ns_mm)
        self.events = CrossingEvents(sol, x0)
        for name, (q0, qd0) in _initial_state(cfg, geom, susp, vc, start_unloaded).items():
            p.resetJointState(self.body, JOINTS[name], q0, qd0, physicsClientId=client)
        self.attach = (geom.front_attach_x_m, geom.front_attach_z_m, geom.rear_attach_x_m,
                       geom.rear_attach_z_m)
        half_l, half_h = 0.5 * v.chassis_length_m, 0.5 * v.chassis_height_m
        law = getattr(controller, "flight_law", None)
        if law is None and cfg.flight.enabled:
            law = FlightLaw(cfg.flight.params(), self.drive.motor)
        self.flight = NoFlight(controller.wheel_torque) if law is None else FlightHook(
            law, law.params.control_period_s, cfg.imu, trial, sol.max_time_s, policy.tick_s,
            GRAVITY_M_S2, controller.wheel_torque)
        self.geo = (*(float(x) for x in (r, x0, x1, h, half_l, half_h, policy.tick_s,
                                         sol.collision_fine_s, sol.ground_run_up_m,
                                         sol.collision_impact_s)),
                    int(sol.collision_late_ticks))


def run_trial(trial: Trial, cfg: SimConfig, *, client: int | None = None,
              keep_client: bool = False, start_unloaded: bool = False,
              controller: VehicleController | None = None) -> Trajectory:
    """Simulate one crossing and return its recorded trajectory.

    The vehicle starts at vc in static equilibrium (analytic sag and tyre
    penetration, front wheels on their front stops at C_p); with
    ``start_unloaded`` the vertical springs start at their free length and
    the chassis is dropped from there (used to measure the static sag).

    The ``controller`` (:class:`~surrogate.control.VehicleController`; default
    :class:`~surrogate.control.OpenLoopController` of the trial) drives the run:
    the damper starts at ``controller.initial_cav_ns_mm`` and the run starts far
    enough back for the detection. When the front wheel is
    ``controller.detection_distance_m`` from the obstacle,
    ``controller.decide(vc_m_s, ho_m)`` is called once with the chassis speed and
    the obstacle height; it returns the commanded c_AV (Ns/mm) and τ (N m, or None
    to hold speed). The damper follows its command with a first-order lag of time
    constant ``controller.damper_time_constant_s``. Every step applies
    ``controller.wheel_torque(t_s, climbing, rim_speed_m_s, dt_s)`` to the four
    wheels (``climbing``: between t1 and t2), clipped per axle to the motor line
    at that axle's wheel speed; the rotor's inertia acts through
    :mod:`~surrogate.sim.drivetrain` (a chassis pitch torque from the change of
    the mean wheel speed).

    A ``controller.flight_law`` (or, when ``cfg.flight.enabled`` and the controller
    brings none, a :class:`~surrogate.control.flight.FlightLaw` of ``cfg.flight``)
    steps at its control rate on the IMU's samples (:mod:`surrogate.sim.imu`); while
    it is active its held torque replaces ``wheel_torque`` (which is then not
    called), clipped per axle the same way, and no step crosses one of its instants
    (:mod:`surrogate.sim.flightloop`). ``flight_active`` records it.

    A trial whose state becomes non-finite or whose wheel sinks through the
    terrain ends early with ``status='diverged'``.

    Without ``client`` the trial runs on this thread's own DIRECT client
    (``surrogate.sim.clients``: connected on first use, never id 0, reset by every
    trial, so the trajectory is bitwise the one of a fresh client). With
    ``keep_client`` it gets a new client that stays connected.
    """
    controller = (OpenLoopController(trial, cfg.drive, cfg.vehicle.wheel_radius_m)
                  if controller is None else controller)
    own, token = client is None, None
    if own:
        if keep_client:
            client = p.connect(p.DIRECT)
        else:
            client, token = clients.acquire()
    failed = True
    try:
        with opt_level():  # the step's functions compile, when they do, at level 1
            scene = _Scene(trial, cfg, client, controller, start_unloaded)
            rec, status, message, decision, unconverged = _step_loop(scene, trial, cfg,
                                                                     client, controller)
        failed = False
    finally:
        if own and not keep_client:
            clients.release(client, token, failed)
    events = scene.events
    return Trajectory(data=rec, trial=trial, config=cfg, x0_m=scene.x0, x1_m=scene.x1,
                      geometry=scene.geom, status=status, message=message,
                      events={"t1_s": events.t1, "t2_contact_s": events.t2_contact,
                              "t2_s": events.t2, "landing_s": events.landing,
                              "unconverged_steps": unconverged, **(decision or {})})


def _constants(scene: _Scene, cfg: SimConfig, controller) -> np.ndarray:
    """The :data:`~surrogate.sim.stepforces.STEP_CONSTANTS` of the scene, as an array."""
    k = np.array((*scene.geo, *scene.policy.params, *scene.law.params, *scene.susp.params,
                  *scene.attach, controller.detection_distance_m,
                  controller.damper_time_constant_s, cfg.vehicle.wheel_to_cylinder_ratio,
                  scene.drive.coupling_kg_m2, cfg.solver.collision_gap_s), dtype=float)
    assert len(k) == len(STEP_CONSTANTS)
    return k


_PYBULLET_CALLS = (p.getJointStates, p.setJointMotorControlArray, p.stepSimulation,
                   p.setPhysicsEngineParameter, p.calculateMassMatrix)


def _loop_arrays(scene: _Scene, trial: Trial, controller, r: float, ticks: int):
    """The :data:`~surrogate.sim.stepforces.LOOP_STATE` array and the
    :class:`~surrogate.sim.stepforces.StepMemory` arrays at the start of the run."""
    loop = np.array([controller.initial_cav_ns_mm, controller.initial_cav_ns_mm,
                     scene.susp.c_long, trial.vc_m_s / r, ticks, 0.0, 0.0])
    mem = StepMemory()
    return loop, (mem.ints, mem.floats, mem.dists, mem.feats, mem.J, mem.v0, mem.f)


def _decide(decide, loop, vx_m_s: float, ho_m: float, t_s: float) -> dict:
    """The controller's decision at the detection, stored in ``loop``; its record."""
    cav_cmd, tau_cmd = decide(vx_m_s, ho_m)
    loop[1] = cav_cmd
    return {"decision_t_s": t_s, "cav_command_ns_mm": float(cav_cmd),
            "tau_command_nm": None if tau_cmd is None else float(tau_cmd)}


def _step_loop(scene: _Scene, trial: Trial, cfg: SimConfig, client: int, controller):
    """Step the scene until the run is over: (records, status, message, decision, unconverged).

    Per step: read the joint states, the flight law at its instants, the mass matrix when
    due, :func:`~surrogate.sim.stepforces.step_kernel`, the wheel torque, apply the forces,
    step; :mod:`~surrogate.sim.fastloop` runs the steps that need no Python.
    """
    sol, events, policy, body, hook = cfg.solver, scene.events, scene.policy, scene.body, \
        scene.flight
    r, h, tick_s, ticks = scene.geo[0], scene.geo[3], policy.tick_s, policy.base
    dt = ticks * tick_s
    decision, decide, wheel_torque = None, controller.decide, hook.wheel_torque
    all_joints, torque_mode = list(range(N_JOINTS)), p.TORQUE_CONTROL
    get_states, set_forces, step, set_param, mass_matrix = _PYBULLET_CALLS
    isfinite, S, kernel = math.isfinite, REDUCED_MAP, step_kernel
    max_ticks = int(round(sol.max_time_s / tick_s))
    mass_every = sol.mass_matrix_interval_steps * policy.base  # ticks
    n_tick, last_mass, obstacle_contact, row, status, message = 0, -10**18, False, 0, "ok", ""
    k, ev = _constants(scene, cfg, controller), events.state
    loop, memory = _loop_arrays(scene, trial, controller, r, ticks)
    minv2, forces = np.zeros((8, 8)), np.zeros(N_JOINTS)
    rec = np.empty((4096, len(RECORD_FIELDS)))
    clip, next_instant, active = scene.clip, hook.next_instant, hook.active
    (w_lo, w_hi), (t_lo, t_hi) = scene.drive.plain_band_rad_s, scene.drive.plain_torque_nm
    fast = fast_loop(scene, client, hook, (max_ticks, mass_every, policy.base), memory,
                     (k, loop, ev, minv2, forces))
    while n_tick < max_ticks:
        stage = STAGE_READ
        if fast is not None and n_tick < next_instant and events.rest_ref is None:
            (stage, n_tick, ticks, last_mass, obstacle_contact, row, code, new_ticks,
             climbing, still, state, tau_f, tau_r) = fast.run(
                rec, n_tick, ticks, last_mass, obstacle_contact, row, next_instant, active,
                hook.torque_nm if active else 0.0)
            dt = ticks * tick_s
            if stage != STAGE_READ:
                X, Z, th, vX, vZ, thd, qfx, qfz, vfx, vfz, wf, qrz, vrz, wr = state
            elif n_tick >= max_ticks:
                continue
        t = n_tick * tick_s
        if stage == STAGE_READ:
            ((X, vX, _, _), (Z, vZ, _, _), (th, thd, _, _), (qfx, vfx, _, _), (qfz, vfz, _, _),
             (_, wf, _, _), (qrz, vrz, _, _), (_, wr, _, _)) = get_states(
                body, READ_JOINTS, physicsClientId=client)
            if n_tick >= next_instant:  # the flight law's sample or control instant
                next_instant, active = hook.tick(n_tick, th, thd, vX, vZ, wf, wr), hook.active
            if (n_tick - last_mass >= (policy.base if obstacle_contact else mass_every)
                    and isfinite(X + Z + th + qfx + qfz + qrz)):
                M = mass_matrix(body, [X, Z, th, qfx, qfz, 0.0, qfx, qfz, 0.0, qrz, 0.0, qrz,
                                       0.0], physicsClientId=client)
                minv2[:, :] = reduced_inverse_mass(np.fromiter(chain(*M), float, N_JOINTS**2), S)
                last_mass = n_tick
            if row == len(rec):
                rec = np.concatenate((rec, np.empty_like(rec)))
            state = (X, Z, th, vX, vZ, thd, qfx, qfz, vfx, vfz, wf, qrz, vrz, wr)
            code, new_ticks, obstacle_contact, climbing, still = kernel(
                k, loop, ev, minv2, *memory, forces, rec, row, t, next_instant - n_tick, active,
                *state)
        if stage != STAGE_DONE:
            if code == STEP_DECIDE:  # once, at the detection: nothing was done yet
                decision = _decide(decide, loop, vX, h, t)
                code, new_ticks, obstacle_contact, climbing, still = kernel(
                    k, loop, ev, minv2, *memory, forces, rec, row, t, next_instant - n_tick,
                    active, *state)
            if code >= STEP_NONFINITE:
                status, message = "diverged", (
                    f"non-finite state at t={t:.5f} s" if code == STEP_NONFINITE
                    else f"wheel sank through the terrain at t={t:.5f} s")
                break
            if new_ticks != ticks:
                ticks = new_ticks
                dt = ticks * tick_s
                set_param(fixedTimeStep=dt, physicsClientId=client)
            # --- drive torque (one command, the motor line per axle) ---
            tau = wheel_torque(t, climbing, r * (0.5 * (wf + wr)), dt)
            if w_lo < wf < w_hi and w_lo < wr < w_hi and t_lo <= tau <= t_hi:
                tau_f = tau_r = tau  # both axles where the line is just the current limits
            else:
                tau_f, tau_r = clip(tau, wf), clip(tau, wr)
            fl = forces.tolist()
            fl[5] = fl[8] = fl[5] + tau_f
            fl[10] = fl[12] = fl[10] + tau_r
            set_forces(body, all_joints, torque_mode, forces=fl, physicsClientId=client)
            out = rec[row]
            out[15], out[16] = tau_f, tau_r
            row += 1
        done = code != STEP_OK
        if code == STEP_STRIKE:
            events.stop_reason = f"chassis struck the terrain at t={t:.4f} s"
        elif (not done and (still or events.rest_ref is not None)
                and events.at_rest(t, (vX, vZ, thd, vfx, vfz, vrz), (wf, wr, tau_f, tau_r))):
            done = True
        if done:
            message = events.stop_reason
            break
        step(physicsClientId=client)
        n_tick += ticks
    else:
        if events.t2 is None:
            message = f"rear axle did not reach the obstacle in {sol.max_time_s:g} s"
    return rec[:row].copy(), status, message, decision, int(loop[6])
