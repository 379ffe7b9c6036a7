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
from surrogate.sim.forces import (
    MAX_CONTACTS,
    contact_forces,
    suspension_forces,
    wheel_contacts,
)
from surrogate.sim.kinematics import chassis_strikes
from surrogate.sim.stepsize import choose_ticks
from surrogate.sim.terrain import FRONT_CORNER, FRONT_FACE, GROUND, terrain_contacts

__all__ = ["StepMemory", "step_forces"]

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
