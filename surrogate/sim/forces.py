"""Force laws of one step: wheel-terrain contacts (equation 1 with Adams friction,
implicit in the velocities) and the suspension's springs, dampers and bump stops.

Generalised coordinates of one side (the reduced model): X, Z, theta, long_f,
vert_f, wheel_f, vert_r, wheel_r. Left and right wheels are mirror images.
"""

from __future__ import annotations

import numpy as np

from surrogate.sim._jit import compiled
from surrogate.sim._kernel import gauss_seidel
from surrogate.sim.model import N_JOINTS
from surrogate.sim.terrain import BACK_CORNER, BACK_FACE, FRONT_CORNER, FRONT_FACE, GROUND

__all__ = ["wheel_contacts", "contact_forces", "stop_force", "Suspension", "REDUCED_MAP",
           "EDGE_FEATURES", "MAX_CONTACTS", "suspension_forces",
           "reduced_inverse_mass"]

#: Obstacle features whose contact is a collision (not rolling on a surface).
EDGE_FEATURES = frozenset({FRONT_FACE, FRONT_CORNER, BACK_FACE, BACK_CORNER})
_FRONT_EDGE = frozenset({FRONT_FACE, FRONT_CORNER})


#: Most contacts at once: two per wheel (the ground and the obstacle's face or corner).
MAX_CONTACTS = 4


@compiled
def wheel_contacts(features, cx, cz, vx, vz, omega, r, ox, oz, ct, st, front, k, dists, feats,
                   J, v0):
    """Write the contacts of one wheel from slot ``k`` on; return
    ``(touches_obstacle, touches_front_edge, next slot)``.

    ``features`` are the terrain features near the wheel, as
    :func:`surrogate.sim.terrain.contacts` returns them (possibly for an
    inflated radius); those closer than ``r`` are contacts. Contact ``i`` gets
    its distance from the wheel centre (``dists[i]``), its terrain feature
    (``feats[i]``), the reduced Jacobian rows of its normal and tangent
    directions (``J[2i]``, ``J[2i + 1]``; generalised coordinates X, Z, theta,
    long_f, vert_f, wheel_f, vert_r, wheel_r of one side) and its normal and
    tangential (slip) velocity at the start of the step (``v0[2i]``, ``v0[2i + 1]``).
    """
    touch = edge = False
    for feat, dist, nx, nz in features:
        if dist >= r:
            continue
        if k >= MAX_CONTACTS:
            raise ValueError("more contacts than MAX_CONTACTS")
        if feat != GROUND:
            touch = True
            if feat == FRONT_FACE or feat == FRONT_CORNER:
                edge = True
        dxp, dzp = -dist * nx, -dist * nz
        tx, tz = nz, -nx
        a, b = 2 * k, 2 * k + 1
        v0[a] = nx * vx + nz * vz
        v0[b] = (vx + omega * dzp) * tx + (vz - omega * dxp) * tz
        ax, az = cx - ox + dxp, cz - oz + dzp  # contact point from the chassis origin
        for row, ex, ez in ((a, nx, nz), (b, tx, tz)):
            vert = ex * st + ez * ct
            arm = dzp * ex - dxp * ez
            J[row, 0], J[row, 1], J[row, 2] = ex, ez, az * ex - ax * ez
            if front:
                J[row, 3], J[row, 4], J[row, 5], J[row, 6], J[row, 7] = (
                    ex * ct - ez * st, vert, arm, 0.0, 0.0)
            else:
                J[row, 3], J[row, 4], J[row, 5], J[row, 6], J[row, 7] = 0.0, 0.0, 0.0, vert, arm
        dists[k] = dist
        feats[k] = feat
        k += 1
    return touch, edge, k


# reduced coordinate -> pybullet joints (left and right sides move together)
_REDUCED = ((0,), (1,), (2,), (3, 6), (4, 7), (5, 8), (9, 11), (10, 12))
#: Selection matrix S (13 x 8): pybullet joints from the reduced coordinates.
REDUCED_MAP = np.zeros((N_JOINTS, len(_REDUCED)))
for _k, _js in enumerate(_REDUCED):
    for _j in _js:
        REDUCED_MAP[_j, _k] = 1.0


@compiled
def reduced_inverse_mass(m_flat, S):
    """Twice the inverse of the mass matrix reduced to one side, 2 (S^T M S)^-1, from
    pybullet's 13 x 13 mass matrix ``M`` flattened row by row."""
    M = m_flat.reshape((N_JOINTS, N_JOINTS))
    return 2.0 * np.linalg.inv(S.T @ M @ S)


@compiled
def contact_forces(law, r, m, dists, J, v0, minv2, dt, damper_c, damper_v, dv_free, f,
                   tol=1e-9, max_sweeps=50):
    """Contact forces of equation 1 with Adams friction and the front longitudinal
    damper force, implicit in the velocities.

    The IMPACT damping (up to 1e4 N s/m on a 0.3 kg wheel), the friction law
    (slope 1.5 mu_s / vs times normal forces of kilonewtons at impact) and the
    front damper c_AV (up to 900 N s/m at the wheel on a 0.35 kg slider, wheel
    and hub) are stiff: evaluated at the start-of-step velocity they overshoot
    or lag within one step of any practical size. They are evaluated at the
    end-of-step velocity v = v0 + dt W F instead, with W = 2 J M_r^-1 J^T the
    inverse inertia of the mirrored wheel pair in the space of the contact
    directions and the slider coordinate (M_r = S^T M S, the mass matrix reduced
    to one side); penetrations (the stiffness term) are those at the start of
    the step. v0 is the start-of-step velocity plus ``dv_free``, the change the
    other (explicit) forces make over the step, estimated from the last step's
    observed acceleration less the implicit forces' part; without it a damper
    balancing a steady force would lag by the factor 1 + c dt W. F = Phi(v0 + dt W F)
    is solved row block by row block (block
    Gauss-Seidel, exact per contact and for the linear damper), started from
    ``f`` (the previous step's forces when its contacts were the same). As
    dt -> 0 the forces tend to equation 1 and -c_AV v at the current state.

    Parameters
    ----------
    law : tuple
        :attr:`surrogate.sim.contact.ContactLaw.params`.
    m : int
        Number of contacts; ``dists[:m]``, ``J[:2m]`` and ``v0[:2m]`` hold them
        (:func:`wheel_contacts`).
    J, v0 : ndarray
        Jacobian rows and start-of-step velocities; row ``2m`` is set here to the
        front slider coordinate's, with velocity ``damper_v``, and ``J dv_free`` is
        added to ``v0`` in place.
    damper_c, damper_v : float
        Damping of the front slider coordinate (N s/m) and its velocity (m/s).
    dv_free : ndarray (8,)
        Velocity change of the reduced coordinates over the step from the other
        forces (zeros without an estimate).
    f : ndarray
        Initial guess on entry, one value per row (2 per contact, then the
        damper), the forces on return.

    Returns
    -------
    converged : bool
    """
    n = 2 * m + 1
    d = n - 1
    for c in range(8):
        J[d, c] = 0.0
    J[d, 3] = 1.0
    v0[d] = damper_v
    for i in range(n):
        acc = 0.0
        for c in range(8):
            acc += J[i, c] * dv_free[c]
        v0[i] += acc
    JM = np.zeros((n, 8))
    for i in range(n):
        for c in range(8):
            acc = 0.0
            for q in range(8):
                acc += J[i, q] * minv2[q, c]
            JM[i, c] = acc
    A = np.empty((n, n))
    for i in range(n):
        for j in range(n):
            acc = 0.0
            for c in range(8):
                acc += JM[i, c] * J[j, c]
            A[i, j] = dt * acc
    return gauss_seidel(law, r, dists[:m], A, v0, f[:n], damper_c, tol, max_sweeps)


@compiled
def stop_force(q, qd, lo, hi, k, c):
    """One-sided bump-stop force on coordinate q outside [lo, hi]."""
    if q > hi:
        f = -k * (q - hi) - c * qd
        return f if f < 0.0 else 0.0
    if q < lo:
        f = k * (lo - q) - c * qd
        return f if f > 0.0 else 0.0
    return 0.0


class Suspension:
    """Spring-damper and bump-stop forces of the suspension in wheel coordinates (SI).

    The front cylinder's spring and damper act on the wheel through the square
    of the lever ratio n (wheel travel per cylinder travel); the front wheel
    rests on its front stop at C_p under the cylinder preload.
    """

    __slots__ = ("k_long", "c_long", "free_long", "k_v", "c_v", "k_s", "c_s",
                 "long_lo", "long_hi", "vert_lo", "vert_hi")

    def __init__(self, vehicle, cav_ns_mm: float):
        n = vehicle.wheel_to_cylinder_ratio
        k_cyl = vehicle.suspension_stiffness_n_mm * 1e3
        self.k_long = k_cyl / n**2
        self.c_long = cav_ns_mm * 1e3 / n**2
        self.free_long = n * vehicle.cylinder_preload_m
        self.k_v = k_cyl
        self.c_v = vehicle.vertical_damping_ns_mm * 1e3
        self.k_s = vehicle.bump_stop_stiffness_n_mm * 1e3
        self.c_s = vehicle.bump_stop_damping_ns_mm * 1e3
        self.long_lo, self.long_hi = -vehicle.dxw_limit_m, 0.0
        self.vert_lo, self.vert_hi = 0.0, vehicle.vertical_stroke_m

    def set_damping(self, cav_ns_mm: float, ratio: float) -> None:
        """Change the front longitudinal damping c_AV (a semi-active damper command)."""
        self.c_long = cav_ns_mm * 1e3 / ratio**2

    def initial_long_m(self) -> float:
        """Front slider position at rest on its front stop under the preload."""
        return self.k_long * self.free_long / (self.k_s + self.k_long)

    @property
    def params(self) -> tuple:
        """``(k_long, free_long, k_v, c_v, k_s, c_s, long_lo, long_hi, vert_lo, vert_hi)``,
        as :func:`suspension_forces` takes them."""
        return tuple(float(x) for x in (self.k_long, self.free_long, self.k_v, self.c_v,
                                         self.k_s, self.c_s, self.long_lo, self.long_hi,
                                         self.vert_lo, self.vert_hi))

    def forces(self, qfx, vfx, qfz, vfz, qrz, vrz):
        """Generalised forces on (long_f, vert_f, vert_r) of one side.

        The front damper c_AV is not included: it is solved implicitly with the
        contacts (:func:`contact_forces`, damping ``c_long``).
        """
        return suspension_forces(self.params, qfx, vfx, qfz, vfz, qrz, vrz)


@compiled
def suspension_forces(sp, qfx, vfx, qfz, vfz, qrz, vrz):
    """:meth:`Suspension.forces` compiled; ``sp`` is :attr:`Suspension.params`."""
    k_long, free_long, k_v, c_v, k_s, c_s, long_lo, long_hi, vert_lo, vert_hi = sp
    f_long = k_long * (free_long - qfx) + stop_force(qfx, vfx, long_lo, long_hi, k_s, c_s)
    f_fv = -k_v * qfz - c_v * vfz + stop_force(qfz, vfz, vert_lo, vert_hi, k_s, c_s)
    f_rv = -k_v * qrz - c_v * vrz + stop_force(qrz, vrz, vert_lo, vert_hi, k_s, c_s)
    return f_long, f_fv, f_rv
