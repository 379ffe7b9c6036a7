"""The forces of one step, compiled: everything the stepper computes between
reading the joint states and applying the joint forces.

From the state and the wheel centres, ``step_forces`` finds the terrain
features near each wheel (``surrogate.sim.terrain.terrain_contacts``),
chooses the step (``surrogate.sim.stepsize.choose_ticks``, with the cap of
each collision's later part), builds the contacts
(``surrogate.sim.forces.wheel_contacts``), solves the implicit contact and
damper forces (``surrogate.sim.forces.contact_forces``), adds the
suspension's (``surrogate.sim.forces.suspension_forces``) and checks for a
chassis strike. What it carries from step to step (the previous forces for
the warm start, velocities and implicit forces for the free-motion estimate,
the start of each wheel's last collision) lives in a ``StepMemory``. Each
function is compiled with numba once per version of the source (``surrogate.sim._jit``).
"""

from __future__ import annotations

import math

import numpy as np

from surrogate.sim._jit import compiled
from surrogate.sim.events import EV_T1, EV_T2, update_events
from surrogate.sim.forces import (
    MAX_CONTACTS,
    contact_forces,
    suspension_forces,
    wheel_contacts,
)
from surrogate.sim.kinematics import chassis_strikes, wheel_centres_compiled
from surrogate.sim.stepsize import choose_ticks
from surrogate.sim.terrain import FRONT_CORNER, FRONT_FACE, GROUND, terrain_contacts

__all__ = ["StepMemory", "step_forces", "step_kernel", "STEP_CONSTANTS", "LOOP_STATE"]

_ROWS = 2 * MAX_CONTACTS + 1


class StepMemory:
    """Arrays :func:`step_forces` keeps between steps (and its scratch space)."""

    __slots__ = ("ints", "floats", "dists", "feats", "J", "v0", "f")

    def __init__(self):
        #: previous front edge, rear edge, number of contacts, has a previous step,
        #: then the previous contacts' (feature, front) codes
        self.ints = np.zeros(4 + MAX_CONTACTS, dtype=np.int64)
        #: previous forces (rows), velocities (8), implicit generalised forces (8), dt,
        #: then the start of the front and the rear wheel's last collision with the
        #: obstacle's front edge and the last instant each touched it
        self.floats = np.zeros(_ROWS + 8 + 8 + 1 + 4)
        self.floats[-4:] = -np.inf
        self.dists = np.zeros(MAX_CONTACTS)
        self.feats = np.zeros(MAX_CONTACTS, dtype=np.int64)
        self.J = np.zeros((_ROWS, 8))
        self.v0 = np.zeros(_ROWS)
        self.f = np.zeros(_ROWS)


@compiled
def step_forces(geo, policy, law, susp, c_long, minv2, ints, floats, dists, feats, J, v0, f,
                t, gap_s, past_t2, X, Z, ct, st, vX, vZ, thd, qfx, qfz, vfx, vfz,
                wf, qrz, vrz, wr, cfx, cfz, vcfx, vcfz, crx, crz, vcrx, vcrz):
    """Step size and forces of one step.

    Parameters
    ----------
    geo : tuple
        ``(r, x0, x1, h, half_length, half_height, tick_s, collision_fine_s,
        ground_run_up_m, collision_impact_s, collision_late_ticks)``.
    policy, law, susp : tuple
        :attr:`StepPolicy.params`, :attr:`ContactLaw.params`, :attr:`Suspension.params`.
    c_long : float
        Damping of the front slider coordinate now (N s/m).
    minv2 : ndarray (8, 8)
        Twice the inverse of the reduced mass matrix.
    ints, floats, dists, feats, J, v0, f : ndarray
        The :class:`StepMemory` arrays.
    t : float
        Time now.
    gap_s : float
        A wheel's contact with the obstacle's front edge is a new collision when it
        has not touched the edge for this long.
    past_t2 : bool
        Whether t2 has passed.

    Returns
    -------
    tuple
        ``(ticks, front_touch, rear_touch, front_edge, rear_edge, airborne, strike,
        converged, n_fo, n_ro, n_fg, n_rg, n_fe, n_re, q)``: the step in ticks; whether
        the front and the rear wheel touch the obstacle and its front edge; whether no
        wheel touches anything; whether the chassis strikes the terrain; whether the
        contact solve converged; the normal forces of the front and rear wheels on the
        obstacle and on the ground and on the obstacle's front edge (one side); and
        ``q``, the generalised forces of one side (X, Z, theta, long_f, vert_f,
        wheel_f, vert_r, wheel_r) without the wheel torque, for both sides together
        on X, Z and theta.
    """
    r, x0, x1, h, half_l, half_h, tick_s, fine_s, run_up_m, impact_s, late_ticks = geo
    la_flight, margin = policy[6], policy[7]
    front_edge_prev, rear_edge_prev = ints[0] != 0, ints[1] != 0
    # --- step size from the features within reach of each wheel ---
    sf = np.hypot(vcfx, vcfz)
    sr = np.hypot(vcrx, vcrz)
    feat_f = terrain_contacts(cfx, cfz, r + la_flight * sf + 10.0 * margin, x0, x1, h)
    feat_r = terrain_contacts(crx, crz, r + la_flight * sr + 10.0 * margin, x0, x1, h)
    # each wheel's collision with the obstacle's front edge: one tick per step for
    # its first impact_s, at most late_ticks for the rest of its window
    o_col = _ROWS + 17
    since = math.inf
    if front_edge_prev:
        since = t - floats[o_col]
    if rear_edge_prev:
        since = min(since, t - floats[o_col + 1])
    late = impact_s < since <= fine_s
    ticks = choose_ticks(policy, r, feat_f, vcfx, vcfz, sf, feat_r, vcrx, vcrz, sr,
                         -vfx if front_edge_prev else 0.0, since <= impact_s,
                         past_t2 or x0 - cfx > run_up_m)
    if late and ticks > late_ticks:
        ticks = late_ticks
    dt = ticks * tick_s
    # --- contacts and their implicit forces ---
    front_touch, front_edge, nf = wheel_contacts(feat_f, cfx, cfz, vcfx, vcfz, thd + wf, r,
                                                 X, Z, ct, st, True, 0, dists, feats, J, v0)
    rear_touch, rear_edge, m = wheel_contacts(feat_r, crx, crz, vcrx, vcrz, thd + wr, r,
                                              X, Z, ct, st, False, nf, dists, feats, J, v0)
    n = 2 * m + 1
    n_prev = 2 * ints[2] + 1
    same = ints[3] != 0 and ints[2] == m
    for i in range(m):
        code = 2 * feats[i] + (1 if i < nf else 0)
        if ints[4 + i] != code:
            same = False
        ints[4 + i] = code
    for i in range(n):
        f[i] = floats[i] if same and n == n_prev else 0.0
    vel = np.array((vX, vZ, thd, vfx, vfz, wf, vrz, wr))
    o_vel, o_qc, o_dt = _ROWS, _ROWS + 8, _ROWS + 16
    dv_free = np.zeros(8)
    if ints[3] != 0:
        ratio = dt / floats[o_dt]
        for c in range(8):
            acc = 0.0
            for q in range(8):
                acc += minv2[c, q] * floats[o_qc + q]
            dv_free[c] = (vel[c] - floats[o_vel + c]) * ratio - dt * acc
    converged = contact_forces(law, r, m, dists, J, v0, minv2, dt, c_long, vfx, dv_free, f)
    qc = np.zeros(8)
    for c in range(8):
        acc = 0.0
        for i in range(n):
            acc += J[i, c] * f[i]
        qc[c] = acc
    for i in range(n):
        floats[i] = f[i]
    for c in range(8):
        floats[o_vel + c] = vel[c]
        floats[o_qc + c] = qc[c]
    floats[o_dt] = dt
    ints[0], ints[1], ints[2], ints[3] = front_edge, rear_edge, m, 1
    for w, edge in ((0, front_edge), (1, rear_edge)):
        if edge:
            if t - floats[o_col + 2 + w] > gap_s:
                floats[o_col + w] = t
            floats[o_col + 2 + w] = t
    n_fo = n_ro = n_fg = n_rg = n_fe = n_re = 0.0
    for i in range(m):
        fn, feat = f[2 * i], feats[i]
        edge = feat == FRONT_FACE or feat == FRONT_CORNER
        if i < nf:
            if feat == GROUND:
                n_fg += fn
            else:
                n_fo += fn
                if edge:
                    n_fe += fn
        elif feat == GROUND:
            n_rg += fn
        else:
            n_ro += fn
            if edge:
                n_re += fn
    # --- suspension, and the generalised forces ---
    f_long, f_fv, f_rv = suspension_forces(susp, qfx, vfx, qfz, vfz, qrz, vrz)
    q = (2.0 * qc[0], 2.0 * qc[1], 2.0 * qc[2], qc[3] + f_long, qc[4] + f_fv, qc[5],
         qc[6] + f_rv, qc[7])
    strike = chassis_strikes(X, Z, ct, st, half_l, half_h, x0, x1, h)
    return (ticks, front_touch, rear_touch, front_edge, rear_edge, m == 0, strike, converged,
            n_fo, n_ro, n_fg, n_rg, n_fe, n_re, q)


#: The constants :func:`step_kernel` reads, in the order of its ``k`` array: the ``geo``,
#: policy, contact-law and suspension tuples of :func:`step_forces`, then the loop's own.
STEP_CONSTANTS = (
    "r", "x0", "x1", "h", "half_l", "half_h", "tick_s", "fine_s", "run_up_m", "impact_s",
    "late_ticks",
    "p_fine", "p_base", "p_ground", "p_flight", "v_imp", "la_imp", "la_flight", "margin",
    "k", "e", "cmax", "d", "mu_s", "mu_d", "vs", "vd",
    "k_long", "free_long", "k_v", "c_v", "k_s", "c_s", "long_lo", "long_hi", "vert_lo",
    "vert_hi",
    "ax_f", "az_f", "ax_r", "az_r", "detect_m", "lag_s", "n_ratio", "coupling", "gap_s",
)
#: The loop's state that :func:`step_kernel` carries in its ``loop`` array.
LOOP_STATE = ("cav", "cav_cmd", "c_long", "w_prev", "ticks", "decided", "unconverged")
_L_CAV, _L_CMD, _L_CLONG, _L_WPREV, _L_TICKS, _L_DECIDED, _L_UNCONV = range(7)
#: :func:`step_kernel`'s codes: a normal step, the run is over (the events say so: a
#: chassis strike or settled; the step is recorded), diverged (non-finite state, a wheel
#: sank; nothing recorded), the controller's decision is due (nothing done: decide, store
#: the command in ``loop`` and call again)
STEP_OK, STEP_STRIKE, STEP_SETTLED, STEP_NONFINITE, STEP_SANK, STEP_DECIDE = range(6)


@compiled
def step_kernel(k, loop, ev, minv2, ints, floats, dists, feats, J, v0, f, forces, rec, row,
                t, cap, active, X, Z, th, vX, vZ, thd, qfx, qfz, vfx, vfz, wf, qrz, vrz, wr):
    """One step between reading the joint states and applying the joint forces.

    Checks the state, computes the wheel centres, the damper's lag towards its command,
    the step size (each coarse step capped to ``cap`` ticks), the forces
    (:func:`step_forces`), the events (:func:`surrogate.sim.events.update_events` on
    ``ev``), the rotor's pitch torque, writes the 13 joint forces without the wheel
    torque into ``forces`` and the record into ``rec[row]`` (all but the torque columns
    15 and 16). ``k`` holds :data:`STEP_CONSTANTS`, ``loop`` :data:`LOOP_STATE`.

    Returns
    -------
    tuple
        ``(code, ticks, obstacle_contact, climbing, still)``: a ``STEP_*`` code, the step
        in ticks, whether a wheel touches the obstacle, whether t1 has passed and t2 not,
        whether the chassis and suspension velocities are all below 1e-3.
    """
    r, x0, x1, h = k[0], k[1], k[2], k[3]
    if not math.isfinite(X + Z + th + vX + vZ + thd + qfx + qfz + vfx + vfz + wf + qrz
                         + vrz + wr):
        return STEP_NONFINITE, 0, False, False, False
    ct, st = math.cos(th), math.sin(th)
    cfx, cfz, vcfx, vcfz, crx, crz, vcrx, vcrz = wheel_centres_compiled(
        X, Z, vX, vZ, thd, ct, st, qfx, qfz, vfx, vfz, qrz, vrz, k[37], k[38], k[39], k[40])
    sink = 0.5 * r
    if cfz < r - sink or crz < r - sink or (x0 <= cfx <= x1 and cfz < h + r - sink):
        return STEP_SANK, 0, False, False, False
    if loop[_L_DECIDED] == 0.0 and x0 - (cfx + r) <= k[41]:
        loop[_L_DECIDED] = 1.0
        return STEP_DECIDE, 0, False, False, False
    tick_s = k[6]
    cav, cav_cmd = loop[_L_CAV], loop[_L_CMD]
    if cav != cav_cmd:
        lag_s = k[42]
        cav = cav_cmd if lag_s <= 0.0 else cav + (cav_cmd - cav) * (
            1.0 - math.exp(-(loop[_L_TICKS] * tick_s) / lag_s))
        loop[_L_CAV] = cav
        loop[_L_CLONG] = cav * 1e3 / k[43] ** 2
    geo = (r, x0, x1, h, k[4], k[5], tick_s, k[7], k[8], k[9], np.int64(k[10]))
    policy = (np.int64(k[11]), min(np.int64(k[12]), cap), min(np.int64(k[13]), cap),
              min(np.int64(k[14]), cap), k[15], k[16], k[17], k[18])
    law = (k[19], k[20], k[21], k[22], k[23], k[24], k[25], k[26])
    susp = (k[27], k[28], k[29], k[30], k[31], k[32], k[33], k[34], k[35], k[36])
    (ticks, front_touch, rear_touch, front_edge, rear_edge, airborne, strike, ok,
     n_fo, n_ro, n_fg, n_rg, n_fe, n_re, q) = step_forces(
        geo, policy, law, susp, loop[_L_CLONG], minv2, ints, floats, dists, feats, J, v0, f,
        t, k[45], not math.isnan(ev[EV_T2]), X, Z, ct, st, vX, vZ, thd, qfx, qfz, vfx, vfz,
        wf, qrz, vrz, wr, cfx, cfz, vcfx, vcfz, crx, crz, vcrx, vcrz)
    loop[_L_TICKS] = ticks
    if not ok:
        loop[_L_UNCONV] += 1.0
    code = update_events(ev, t, front_touch, rear_touch, n_re > 0.0, crx, airborne, strike,
                         thd, vZ)
    dt = ticks * tick_s
    w_mean = 0.5 * (wf + wr)
    q_x, q_z, q_th, q_fl, q_fv, q_fw, q_rv, q_rw = q
    q_th += k[44] * (w_mean - loop[_L_WPREV]) / dt
    loop[_L_WPREV] = w_mean
    forces[0], forces[1], forces[2] = q_x, q_z, q_th
    forces[3], forces[4], forces[5] = q_fl, q_fv, q_fw
    forces[6], forces[7], forces[8] = q_fl, q_fv, q_fw
    forces[9], forces[10], forces[11], forces[12] = q_rv, q_rw, q_rv, q_rw
    out = rec[row]
    out[0], out[1], out[2], out[3], out[4], out[5], out[6] = t, X, Z, th, vX, vZ, thd
    out[7], out[8], out[9], out[10], out[11] = qfx, qfz, vfx, vfz, wf
    out[12], out[13], out[14] = qrz, vrz, wr
    out[17], out[18], out[19], out[20] = n_fo, n_ro, n_fg, n_rg
    out[21], out[22], out[23] = front_touch, rear_touch, dt
    out[24], out[25], out[26], out[27] = front_edge, rear_edge, n_fe, n_re
    out[28], out[29], out[30], out[31] = airborne, strike, cav, active
    still = (abs(vX) < 1e-3 and abs(vZ) < 1e-3 and abs(thd) < 1e-3 and abs(vfx) < 1e-3
             and abs(vfz) < 1e-3 and abs(vrz) < 1e-3)
    climbing = not math.isnan(ev[EV_T1]) and math.isnan(ev[EV_T2])
    return (STEP_OK if code == 0 else (STEP_STRIKE if code == 1 else STEP_SETTLED), ticks,
            front_touch or rear_touch, climbing, still)
