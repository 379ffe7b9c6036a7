"""The step loop compiled: many steps in one call, on Bullet's C API.

:func:`~surrogate.sim.stepper.run_trial`'s loop is Python around pybullet calls;
this module runs the same steps in one compiled call (:func:`run_steps`): it reads
the joint states, computes the mass matrix when due, calls
:func:`~surrogate.sim.stepforces.step_kernel`, the speed loop
(:meth:`~surrogate.control.speed.SpeedController.wheel_torque`'s arithmetic, or the
flight law's held torque while it is active), the motor line per axle
(:meth:`~surrogate.control.motor.MotorLine.clip`), applies the forces, records and
steps, with pybullet's own C calls in pybullet's order (:mod:`surrogate.sim._b3calls`)
and the same floating-point operations in the same order, so its trajectories are
bitwise those of the Python loop.

It hands the step back to the Python loop wherever Python is needed, at one of
three stages: before the step's state is read (a flight-law or IMU instant, a
full record buffer, a rest begun; :data:`STAGE_READ`), after the step's kernel
(the controller's decision is due, or the state diverged; :data:`STAGE_KERNEL`),
after the step's forces were applied and recorded (the run may be over: the kernel
says so, or every velocity is below the rest threshold; :data:`STAGE_DONE`).
:class:`FastLoop` is the loop's Python side; :func:`fast_loop` builds it, or returns
None (the Python loop runs every step) when the controller's torque is not the
standard speed loop, when pybullet's C API cannot be used, or when
:data:`COMPILED` is False.
"""

from __future__ import annotations

import numpy as np

from surrogate._pybullet import pybullet as p
from surrogate.control.motor import MotorLine
from surrogate.control.speed import SpeedController
from surrogate.sim import _b3
from surrogate.sim._b3calls import (
    bullet_api,
    mass_matrix,
    read_states,
    set_time_step,
    set_torques,
    step,
)
from surrogate.sim._jit import compiled
from surrogate.sim.flightloop import FlightHook, NoFlight
from surrogate.sim.forces import REDUCED_MAP, reduced_inverse_mass
from surrogate.sim.model import N_JOINTS, READ_JOINTS
from surrogate.sim.stepforces import STEP_DECIDE, STEP_NONFINITE, STEP_OK, step_kernel

__all__ = ["FastLoop", "fast_loop", "run_steps", "COMPILED", "STAGE_READ", "STAGE_KERNEL",
           "STAGE_DONE"]

#: Whether :func:`fast_loop` may run the compiled loop (False: Python for every step).
COMPILED = True
#: Where :func:`run_steps` hands the step back: before reading the state, after the
#: kernel, after the forces were applied; a C call failed.
STAGE_READ, STAGE_KERNEL, STAGE_DONE, STAGE_FAILED = range(4)
# slots of the parameter array ``sp``
(_VC, _KP, _KI, _INTEG, _INV_R, _TAU0, _K, _LIM, _BRAKE, _V_LO, _V_HI, _HAS_CLIMB, _CLIMB,
 _S_TAU0, _S_INV_W0, _S_LIM, _S_BRAKE, _M_TAU0, _M_INV_W0, _M_LIM, _M_BRAKE, _W_LO, _W_HI,
 _T_LO, _T_HI, _HELD, _TICK, _R) = range(28)


@compiled
def _clip(tau0, inv_w0, lim, brake, command_nm, omega_rad_s):
    """:meth:`~surrogate.control.motor.MotorLine.clip`."""
    x = tau0 * omega_rad_s * inv_w0
    hi = tau0 - x
    if hi > lim:
        hi = lim
    lo = -tau0 - x
    if lo < -brake:
        lo = -brake
    if command_nm >= hi:
        return hi if hi >= lo or omega_rad_s <= 0.0 else lo
    if command_nm <= lo:
        return lo if hi >= lo or omega_rad_s > 0.0 else hi
    return command_nm


@compiled
def _speed_torque(sp, climbing, rim_speed_m_s, dt_s):
    """:meth:`~surrogate.control.speed.SpeedController.wheel_torque` on ``sp``."""
    if sp[_HAS_CLIMB] != 0.0 and climbing:
        return _clip(sp[_S_TAU0], sp[_S_INV_W0], sp[_S_LIM], sp[_S_BRAKE], sp[_CLIMB],
                     rim_speed_m_s * sp[_INV_R])
    tau0, k, lim, brake = sp[_TAU0], sp[_K], sp[_LIM], sp[_BRAKE]
    if sp[_V_LO] < rim_speed_m_s < sp[_V_HI]:
        lo, hi = -brake, lim
    else:
        hi = tau0 - k * rim_speed_m_s
        if hi > lim:
            hi = lim
        lo = -tau0 - k * rim_speed_m_s
        if lo < -brake:
            lo = -brake
        if hi < lo:
            if rim_speed_m_s > 0.0:
                hi = lo
            else:
                lo = hi
    err = sp[_VC] - rim_speed_m_s
    tau = sp[_KP] * err + sp[_KI] * sp[_INTEG]
    if lo < tau < hi or (tau >= hi and err < 0) or (tau <= lo and err > 0):
        sp[_INTEG] += err * dt_s
    return hi if tau > hi else (lo if tau < lo else tau)


@compiled
def _axle_torques(sp, active, climbing, wf, wr, dt):
    """The wheel torque of the step, clipped per axle: (front, rear)."""
    r = sp[_R]
    tau = sp[_HELD] if active else _speed_torque(sp, climbing, r * (0.5 * (wf + wr)), dt)
    if (sp[_W_LO] < wf < sp[_W_HI] and sp[_W_LO] < wr < sp[_W_HI]
            and sp[_T_LO] <= tau <= sp[_T_HI]):
        return tau, tau
    return (_clip(sp[_M_TAU0], sp[_M_INV_W0], sp[_M_LIM], sp[_M_BRAKE], tau, wf),
            _clip(sp[_M_TAU0], sp[_M_INV_W0], sp[_M_LIM], sp[_M_BRAKE], tau, wr))


@compiled
def _update_mass(fp, h, body, s, q, dof, mflat, S, minv2):
    """The mass matrix at state ``s`` into ``minv2`` (:func:`reduced_inverse_mass`)."""
    q[0], q[1], q[2], q[3], q[4], q[5] = s[0], s[1], s[2], s[6], s[7], 0.0
    q[6], q[7], q[8], q[9], q[10], q[11], q[12] = s[6], s[7], 0.0, s[11], 0.0, s[11], 0.0
    if not mass_matrix(fp, h, body, q, dof, mflat):
        return False
    minv2[:, :] = reduced_inverse_mass(mflat, S)
    return True


@compiled
def run_steps(fp, h, body, cst, sp, joints, dofs, buf, S, k, loop, ev, minv2, ints, floats,
              dists, feats, J, v0, f, forces, rec, s, n_tick, ticks, last_mass,
              obstacle_contact, row):
    """Steps until Python is needed (see the module); the last state read in ``s``.

    Parameters
    ----------
    fp, h, body : int64 array, int, int
        The C functions' addresses (:func:`~surrogate.sim._b3calls.bullet_api`), the
        client's C handle, the vehicle's body id.
    cst : int64 array
        Max ticks, ticks between mass matrices, base ticks, the next flight instant,
        whether the flight law is active, the torque control mode.
    sp : float array
        The speed loop's and the motor lines' parameters (the module's slots); its
        integral is updated in place.
    joints, dofs, buf, S : arrays
        The joints read, every joint's velocity index, scratch buffers, the reduced map.
    k, loop, ev, minv2, ints, floats, dists, feats, J, v0, f, forces : arrays
        The kernel's arguments (:func:`~surrogate.sim.stepforces.step_kernel`).
    rec, s : float arrays
        The record (rows from ``row`` on are written) and the last state.
    n_tick, ticks, last_mass, obstacle_contact, row : int, int, int, bool, int
        Where the loop stands.

    Returns
    -------
    tuple
        ``(stage, n_tick, ticks, last_mass, obstacle_contact, row, code, new_ticks,
        climbing, still)``; ``s`` holds the 14 state values, then the axle torques.
    """
    max_ticks, mass_every, base, next_instant, mode = cst[0], cst[1], cst[2], cst[3], cst[5]
    active = cst[4] != 0
    tick_s = sp[_TICK]
    dt = ticks * tick_s
    sensor, reads, q, mflat, fl, dof = buf
    code, new_ticks, climbing, still = STEP_OK, ticks, False, False
    while n_tick < max_ticks:
        if n_tick >= next_instant or row == rec.shape[0]:
            return (STAGE_READ, n_tick, ticks, last_mass, obstacle_contact, row, code,
                    new_ticks, climbing, still)
        t = n_tick * tick_s
        if not read_states(fp, h, body, joints, sensor, reads):
            break
        X, vX, Z, vZ, th, thd = reads[0], reads[1], reads[2], reads[3], reads[4], reads[5]
        qfx, vfx, qfz, vfz, wf = reads[6], reads[7], reads[8], reads[9], reads[11]
        qrz, vrz, wr = reads[12], reads[13], reads[15]
        s[0], s[1], s[2], s[3], s[4], s[5], s[6] = X, Z, th, vX, vZ, thd, qfx
        s[7], s[8], s[9], s[10], s[11], s[12], s[13] = qfz, vfx, vfz, wf, qrz, vrz, wr
        if (n_tick - last_mass >= (base if obstacle_contact else mass_every)
                and np.isfinite(X + Z + th + qfx + qfz + qrz)):
            if not _update_mass(fp, h, body, s, q, dof, mflat, S, minv2):
                break
            last_mass = n_tick
        code, new_ticks, obstacle_contact, climbing, still = step_kernel(
            k, loop, ev, minv2, ints, floats, dists, feats, J, v0, f, forces, rec, row, t,
            next_instant - n_tick, active, X, Z, th, vX, vZ, thd, qfx, qfz, vfx, vfz, wf,
            qrz, vrz, wr)
        if code == STEP_DECIDE or code >= STEP_NONFINITE:
            return (STAGE_KERNEL, n_tick, ticks, last_mass, obstacle_contact, row, code,
                    new_ticks, climbing, still)
        if new_ticks != ticks:
            ticks = new_ticks
            dt = ticks * tick_s
            set_time_step(fp, h, dt)
        tau_f, tau_r = _axle_torques(sp, active, climbing, wf, wr, dt)
        fl[:] = forces
        fl[5] = fl[8] = fl[5] + tau_f
        fl[10] = fl[12] = fl[10] + tau_r
        set_torques(fp, h, body, mode, dofs, fl)
        rec[row, 15], rec[row, 16] = tau_f, tau_r
        row += 1
        s[14], s[15] = tau_f, tau_r
        if code != STEP_OK or still:
            return (STAGE_DONE, n_tick, ticks, last_mass, obstacle_contact, row, code,
                    new_ticks, climbing, still)
        if not step(fp, h):
            break
        n_tick += ticks
    else:
        return (STAGE_READ, n_tick, ticks, last_mass, obstacle_contact, row, code, new_ticks,
                climbing, still)
    return (STAGE_FAILED, n_tick, ticks, last_mass, obstacle_contact, row, code, new_ticks,
            climbing, still)


class FastLoop:
    """The Python side of :func:`run_steps` for one trial: its arrays and parameters.

    Build it with :func:`fast_loop`; :meth:`run` steps until Python is needed.
    """

    __slots__ = ("args", "cst", "sp", "state", "speed")

    def __init__(self, fp, handle, body, speed, scene, dofs, memory, arrays, cst):
        self.speed = speed
        m, lm = speed.motor, scene.drive.motor
        tau0, k, lim, brake, v_lo, v_hi = speed._line
        (w_lo, w_hi), (t_lo, t_hi) = scene.drive.plain_band_rad_s, scene.drive.plain_torque_nm
        self.sp = np.array((speed.vc, speed.kp, speed.ki, 0.0, speed.inv_r, tau0, k, lim, brake,
                            v_lo, v_hi, 0.0, 0.0, m.tau0, m.inv_w0, m.lim, m.brake, lm.tau0,
                            lm.inv_w0, lm.lim, lm.brake, w_lo, w_hi, t_lo, t_hi, 0.0,
                            scene.policy.tick_s, scene.geo[0]), dtype=float)
        self.cst = np.array(cst, dtype=np.int64)
        self.state = np.zeros(16)
        buf = (np.zeros(9), np.zeros(2 * len(READ_JOINTS)), np.zeros(N_JOINTS),
               np.zeros(N_JOINTS * N_JOINTS), np.zeros(N_JOINTS), np.zeros(1, dtype=np.int32))
        k_arr, loop, ev, minv2, forces = arrays
        self.args = (fp, np.int64(handle), np.int64(body), self.cst, self.sp,
                     np.array(READ_JOINTS, dtype=np.int64), np.array(dofs, dtype=np.int64), buf,
                     REDUCED_MAP, k_arr, loop, ev, minv2, *memory, forces)

    def run(self, rec, n_tick, ticks, last_mass, obstacle_contact, row, next_instant, active,
            held_torque_nm):
        """:func:`run_steps` from tick ``n_tick``; its tuple (the state in :attr:`state`)."""
        sp, speed = self.sp, self.speed
        sp[_VC], sp[_KP], sp[_KI] = speed.vc, speed.kp, speed.ki  # a controller may retune
        sp[_INTEG] = speed.integ
        climb = speed.climb_torque_nm
        sp[_HAS_CLIMB], sp[_CLIMB] = (0.0, 0.0) if climb is None else (1.0, climb)
        sp[_HELD] = held_torque_nm
        self.cst[3], self.cst[4] = next_instant, active
        out = run_steps(*self.args, rec, self.state, n_tick, ticks, last_mass,
                        obstacle_contact, row)
        speed.integ = float(sp[_INTEG])
        if out[0] == STAGE_FAILED:
            raise RuntimeError(f"pybullet's C API failed at tick {out[1]} of the step loop")
        *state, tau_f, tau_r = self.state.tolist()
        return (*out, state, tau_f, tau_r)


def fast_loop(scene, client: int, hook, cst, memory, arrays) -> FastLoop | None:
    """The compiled loop of one trial, or None where the Python loop must run every step.

    ``cst``: max ticks, ticks between mass matrices, base ticks (the rest is filled
    per call); ``memory``: the :class:`~surrogate.sim.stepforces.StepMemory` arrays;
    ``arrays``: the kernel's constants, loop state, events, ``minv2`` and joint forces.
    """
    if not COMPILED or type(hook) not in (NoFlight, FlightHook):
        return None
    torque = hook.wheel_torque if type(hook) is NoFlight else hook.controller_torque
    speed = getattr(torque, "__self__", None)
    if (getattr(torque, "__func__", None) is not SpeedController.wheel_torque
            or not isinstance(speed, SpeedController) or type(speed.motor) is not MotorLine
            or type(scene.drive.motor) is not MotorLine):
        return None  # another torque, or a motor line with a clip of its own: Python
    fp = bullet_api()
    handle = _b3.client_handle(client) if fp is not None else 0
    if handle == 0:
        return None
    dofs = [p.getJointInfo(scene.body, j, physicsClientId=client)[4] for j in range(N_JOINTS)]
    return FastLoop(fp, handle, scene.body, speed, scene, dofs, memory, arrays,
                    (*cst, 0, 0, _b3.CONTROL_MODE_TORQUE))
