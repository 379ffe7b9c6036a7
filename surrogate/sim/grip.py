"""The tyre's grip over a recorded trajectory: each wheel's slip ratio and slip
velocity at every loaded contact, and the dataset's grip columns.

The wheel centres and their velocities are computed for all samples at once
(``surrogate.sim.kinematics.wheel_centres`` on arrays); the contacts of each
loaded sample come from the compiled terrain geometry of
:mod:`surrogate.sim.terrain` in one compiled loop, which does in machine code
the same floating-point operations, in the same order, as a Python loop over
``surrogate.sim.terrain.contacts`` would: the columns are the same to the bit.
"""

from __future__ import annotations

import numpy as np

from surrogate.sim._jit import compiled
from surrogate.sim.contact import ContactLaw
from surrogate.sim.kinematics import wheel_centres
from surrogate.sim.terrain import GROUND, terrain_contacts

__all__ = ["slip_ratio", "slip_samples", "grip_columns", "SLIP_MIN_SPEED_M_S"]

SLIP_MIN_SPEED_M_S = 0.1
"""Smallest denominator of the slip ratio (m/s): below it a wheel at rest, where
(r w - v_t) / max(|r w|, |v_t|) is 0 / 0, reads as a slip velocity over 0.1 m/s
(a tenth of the slowest DoE speed's 3 m/s: it never acts while the vehicle runs)."""


def slip_ratio(rolling_m_s, tangential_m_s, min_speed_m_s: float = SLIP_MIN_SPEED_M_S):
    """Longitudinal slip ratio ``(r w - v_t) / max(|r w|, |v_t|, v_min)``.

    Positive when the wheel turns faster than it rolls (driving), negative when
    it turns slower (braking, or sliding), 1 for a wheel spinning in place.

    Parameters
    ----------
    rolling_m_s : float or ndarray
        ``r w``: the wheel's spin times the distance from its centre to the
        contact point (m/s).
    tangential_m_s : float or ndarray
        ``v_t``: the wheel centre's velocity along the contact tangent (m/s).
    min_speed_m_s : float, default=SLIP_MIN_SPEED_M_S
        ``v_min``, the guard of the denominator.

    Examples
    --------
    >>> round(float(slip_ratio(5.0, 4.0)), 12)
    0.2
    >>> float(slip_ratio(3.0, 6.0))
    -0.5
    >>> round(float(slip_ratio(0.02, 0.0)), 12)
    0.2
    """
    w = np.asarray(rolling_m_s, dtype=float)
    v = np.asarray(tangential_m_s, dtype=float)
    return (w - v) / np.maximum(np.maximum(np.abs(w), np.abs(v)), min_speed_m_s)


@compiled
def _loaded_contacts(cx, cz, vx, vz, omega, n_ground, n_obs, r, x0, x1, h):
    """(index, r w, v_t) of every contact carrying a normal force, in sample order."""
    n = cx.shape[0]
    idx = np.empty(2 * n, np.int64)
    roll = np.empty(2 * n)
    tang = np.empty(2 * n)
    m = 0
    for k in range(n):
        if not (n_ground[k] > 0.0 or n_obs[k] > 0.0):
            continue
        for feat, dist, nx, nz in terrain_contacts(cx[k], cz[k], r, x0, x1, h):
            if (n_ground[k] if feat == GROUND else n_obs[k]) > 0.0:
                idx[m] = k
                roll[m] = omega[k] * dist
                tang[m] = vx[k] * nz - vz[k] * nx
                m += 1
    return idx[:m], roll[:m], tang[:m]


def slip_samples(traj, wheel: str, start: int = 0, stop: int | None = None):
    """Slip ratio and slip velocity of one wheel at every loaded contact of samples
    ``start:stop``.

    At a contact with unit normal n = (nx, nz) from the terrain to the wheel
    centre (the ground: vertical; the obstacle's corner: along the line from
    the corner to the centre; a face: horizontal), the tangent is
    t = (nz, -nx), forward along the surface, and ``v_t`` the wheel centre's
    velocity along t (:func:`~surrogate.sim.kinematics.wheel_centres`). The
    rolling speed is the wheel's absolute spin (pitch rate plus wheel joint
    speed) times the distance from the centre to the contact, and the slip
    velocity ``v_t - r w`` is the one the contact law's friction sees
    (:func:`~surrogate.sim.forces.wheel_contacts`). A contact counts while its
    recorded normal force (``n_<wheel>_ground`` or ``n_<wheel>_obs``) is positive.
    The contact (feature, normal, distance) is the one of the sample's
    start-of-step state, the velocities those at the end of its step (the next
    sample; the last sample's own): the contact law evaluates friction
    implicitly at the end-of-step slip velocity, so that is the slip its force
    acted at. (At the step a collision begins, the start-of-step slip is the
    kinematic mismatch of the wheel's spin with the new contact, 1 - cos(theta)
    = h / r on the obstacle's corner, which the impact's friction removes
    within that one step.)

    Parameters
    ----------
    traj : Trajectory
    wheel : {"front", "rear"}
    start, stop : int
        Sample range.

    Returns
    -------
    index, slip, slip_velocity_m_s : ndarray
        Sample index, slip ratio (:func:`slip_ratio`) and slip velocity of every
        loaded contact, in sample order (two contacts of a sample both appear).
    """
    g, r = traj.geometry, traj.config.vehicle.wheel_radius_m
    n = traj.data.shape[0]
    ks = np.arange(n)[slice(start, stop)]
    nxt = np.minimum(ks + 1, n - 1)  # the end of each sample's step

    def centres(rows):
        th = traj["theta"][rows]
        return wheel_centres(
            traj["x"][rows], traj["z"][rows], traj["vx"][rows], traj["vz"][rows],
            traj["theta_dot"][rows], np.cos(th), np.sin(th), traj["qfx"][rows],
            traj["qfz"][rows], traj["vfx"][rows], traj["vfz"][rows], traj["qrz"][rows],
            traj["vrz"][rows], g.front_attach_x_m, g.front_attach_z_m, g.rear_attach_x_m,
            g.rear_attach_z_m)

    pos, vel = centres(ks), centres(nxt)
    front = wheel == "front"
    j = 0 if front else 4
    omega = traj["theta_dot"][nxt] + traj["wf" if front else "wr"][nxt]
    f64 = np.ascontiguousarray
    idx, roll, tang = _loaded_contacts(
        f64(pos[j], float), f64(pos[j + 1], float), f64(vel[j + 2], float),
        f64(vel[j + 3], float), f64(omega, float), f64(traj[f"n_{wheel}_ground"][ks], float),
        f64(traj[f"n_{wheel}_obs"][ks], float), float(r), float(traj.x0_m), float(traj.x1_m),
        float(traj.trial.ho_m))
    return idx + (start or 0), slip_ratio(roll, tang), tang - roll


def grip_columns(traj, start: int, stop: int) -> dict:
    """The dataset's slip columns over samples ``start:stop``.

    ``slip_<wheel>_max``: the slip ratio of largest magnitude (signed);
    ``grip_saturated_<wheel>``: the slip velocity reached the friction law's
    dynamic transition velocity at one of the loaded contacts. A wheel with no
    loaded contact in the range has neither key.
    """
    vd = ContactLaw.from_config(traj.config.contact).vd
    out = {}
    for wheel in ("front", "rear"):
        _, s, v_slip = slip_samples(traj, wheel, start, stop)
        if s.size:
            out[f"slip_{wheel}_max"] = float(s[int(np.argmax(np.abs(s)))])
            out[f"grip_saturated_{wheel}"] = bool(np.any(np.abs(v_slip) >= vd))
    return out
