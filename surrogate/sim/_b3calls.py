"""pybullet's calls of the step loop, compiled: the same C calls in the same order as
pybullet.c's ``getJointStates``, ``setJointMotorControlArray`` (torque control),
``stepSimulation``, ``calculateMassMatrix`` and ``setPhysicsEngineParameter``
(``fixedTimeStep`` only), on a client's C handle (:mod:`surrogate.sim._b3`).

Each takes ``fp``, the addresses of :data:`surrogate.sim._b3.FUNCTIONS`, and the
handle ``h``; each returns False where pybullet would raise (a failed status).
:func:`bullet_api` checks the C API on a client of its own (the handle's client
answers, a joint state read through it equals ``getJointStates``') and returns the
addresses, or None, saying why once in the log: the step loop then stays in Python.
"""

from __future__ import annotations

import logging

import numpy as np

from surrogate._pybullet import pybullet as p
from surrogate.sim import _b3
from surrogate.sim._b3 import CMD_ACTUAL_STATE_DONE, CMD_MASS_MATRIX_DONE, c_call
from surrogate.sim._jit import compiled

__all__ = ["bullet_api", "probe", "read_states", "set_torques", "step", "mass_matrix",
           "set_time_step"]

_can_submit = c_call("i:p")
_submit = c_call("p:pp")
_status_type = c_call("i:p")
_state_init = c_call("p:pi")
_joint_state = c_call("i:ppip")
_control_init = c_call("p:pii")
_set_torque = c_call("i:pid")
_step_init = c_call("p:p")
_mass_init = c_call("p:pipi")
_mass_flags = c_call("v:pi")
_mass_result = c_call("i:pppp")
_param_init = c_call("p:p")
_param_dt = c_call("i:pd")
_CAN, _SUBMIT, _TYPE, _STATE, _JOINT, _CONTROL, _TORQUE, _STEP, _MASS, _FLAGS, _MASS_OUT, \
    _PARAM, _DT = range(13)
_log = logging.getLogger(__name__)


@compiled
def probe(fp, h, body, out):
    """1 if the handle's client answers and joint 0's state reads into ``out[:9]``."""
    if _can_submit(fp[_CAN], h) == 0:
        return 0
    status = _submit(fp[_SUBMIT], h, _state_init(fp[_STATE], h, body))
    if _status_type(fp[_TYPE], status) != CMD_ACTUAL_STATE_DONE:
        return 0
    return _joint_state(fp[_JOINT], h, status, 0, out)


@compiled
def read_states(fp, h, body, joints, sensor, out):
    """Position and velocity of each of ``joints`` into ``out`` (2 per joint), one request."""
    status = _submit(fp[_SUBMIT], h, _state_init(fp[_STATE], h, body))
    if _status_type(fp[_TYPE], status) != CMD_ACTUAL_STATE_DONE:
        return False
    for i in range(len(joints)):
        if _joint_state(fp[_JOINT], h, status, joints[i], sensor) == 0:
            return False
        out[2 * i] = sensor[0]
        out[2 * i + 1] = sensor[1]
    return True


@compiled
def set_torques(fp, h, body, mode, dofs, torques):
    """Torque control of the joints whose velocity indices are ``dofs``: one command."""
    cmd = _control_init(fp[_CONTROL], h, body, mode)
    for i in range(len(dofs)):
        _set_torque(fp[_TORQUE], cmd, dofs[i], torques[i])
    _submit(fp[_SUBMIT], h, cmd)
    return True


@compiled
def step(fp, h):
    """One ``stepSimulation``."""
    if _can_submit(fp[_CAN], h) == 0:
        return False
    _submit(fp[_SUBMIT], h, _step_init(fp[_STEP], h))
    return True


@compiled
def mass_matrix(fp, h, body, q, dof, out):
    """The mass matrix at positions ``q``, row by row into ``out`` (len(q)**2 values)."""
    cmd = _mass_init(fp[_MASS], h, body, q, len(q))
    _mass_flags(fp[_FLAGS], cmd, 0)
    status = _submit(fp[_SUBMIT], h, cmd)
    if _status_type(fp[_TYPE], status) != CMD_MASS_MATRIX_DONE:
        return False
    _mass_result(fp[_MASS_OUT], h, status, dof, 0)
    if dof[0] != len(q):
        return False
    _mass_result(fp[_MASS_OUT], h, status, 0, out)
    return True


@compiled
def set_time_step(fp, h, dt):
    """``setPhysicsEngineParameter(fixedTimeStep=dt)``."""
    cmd = _param_init(fp[_PARAM], h)
    _param_dt(fp[_DT], cmd, dt)
    _submit(fp[_SUBMIT], h, cmd)
    return True


def _check(addrs) -> str:
    """'' if the handles and the C API work on a client of their own, else what failed."""
    client = p.connect(p.DIRECT)
    try:
        body = p.createMultiBody(
            0.0, -1, -1, [0, 0, 1], linkMasses=[0.5], linkCollisionShapeIndices=[-1],
            linkVisualShapeIndices=[-1], linkPositions=[[0.1, 0, 0]],
            linkOrientations=[[0, 0, 0, 1]], linkInertialFramePositions=[[0, 0, 0]],
            linkInertialFrameOrientations=[[0, 0, 0, 1]], linkParentIndices=[0],
            linkJointTypes=[p.JOINT_REVOLUTE], linkJointAxis=[[0, 1, 0]],
            physicsClientId=client)
        p.resetJointState(body, 0, 0.25, -1.5, physicsClientId=client)
        h = _b3.client_handle(client)
        if h == 0:
            return f"{_b3._TABLE}[{client}] is empty"
        other = p.connect(p.DIRECT)  # the table's slots follow connect and disconnect
        try:
            h_other = _b3.client_handle(other)
        finally:
            p.disconnect(physicsClientId=other)
        if h_other in (0, h) or _b3.client_handle(other) != 0:
            return f"{_b3._TABLE} does not follow the clients connected"
        got = np.zeros(9)
        if probe(addrs, h, body, got) != 1:
            return "the handle's client does not answer"
        want = p.getJointStates(body, [0], physicsClientId=client)[0]
        if got[0] != want[0] or got[1] != want[1]:
            return f"the C API read {got[:2]} where getJointStates read {want[:2]}"
        return _check_mass_matrix(addrs, h, body, client)
    finally:
        p.disconnect(physicsClientId=client)


def _check_mass_matrix(addrs, h, body, client) -> str:
    """'' if the C API's mass matrix is pybullet's, else what differs."""
    q, dof, out = np.array([0.25]), np.zeros(1, dtype=np.int32), np.zeros(1)
    if not mass_matrix(addrs, h, body, q, dof, out):
        return "the C API's mass matrix command did not complete"
    want = p.calculateMassMatrix(body, [0.25], physicsClientId=client)
    if out[0] != want[0][0]:
        return f"the C API's mass matrix {out[0]} is not calculateMassMatrix's {want[0][0]}"
    return ""


def bullet_api():
    """The addresses of :data:`~surrogate.sim._b3.FUNCTIONS` (int64 array), or None."""
    state = _b3._state
    if "addrs" not in state:
        try:
            found = _b3.locate()
            reason = found if isinstance(found, str) else ""
            if not reason:
                state["table"] = found[1]
                reason = _check(found[0])
        except Exception as exc:  # any failure of the check leaves the Python loop
            reason = f"the C API check failed ({type(exc).__name__}: {exc})"
        state["addrs"] = None if reason else found[0]
        if reason:
            state.pop("table", None)
            _log.info("step loop in Python: %s", reason)
    return state["addrs"]
