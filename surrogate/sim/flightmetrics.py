"""The ballistic phase's metrics: the rotation the vehicle keeps in flight, the landing's
acceleration and the flight law's time.

Airborne, gravity acts through the centre of mass (CoM), so the total angular
momentum about it is fixed from take-off to touchdown, whatever the suspension
and the wheels exchange inside the vehicle; wheel torque only moves it between
the spinning wheels (with the geared rotor) and the chassis. Columns (pitch rates
nose-up positive, as ``pitch_rate_t2_rad_s``):

- ``pitch_rate_flight_rad_s``: ``(L - (4 I_w + s G I_r) ω_g) / I``, at the
  take-off sample (the first sample of the flight the landing ends): ``L`` the
  system's angular momentum about its CoM (``angular_momentum``), ``ω_g =
  vx_CoM / r`` the wheels' ground speed at the CoM's horizontal speed, ``I`` the
  system's pitch inertia about its CoM (``pitch_inertia``). It is the pitch
  rate the whole vehicle turns at once its wheels (and rotor) spin at ground
  speed: the rotation it keeps through the flight and lands with unless a flight
  law trades wheel speed for it. NaN without a flight.
- ``pitch_rate_flight_mean_rad_s``: the chassis' mean pitch rate over the flight,
  ``(θ(landing) − θ(take-off)) / flight duration``.
- ``touchdown_accel_peak_m_s2``: the largest magnitude of the chassis' vertical
  acceleration in the 50 ms after the landing, as a 1 kHz accelerometer sees it:
  the mean acceleration ``Δvz / 1 ms`` over 1 ms windows from the landing
  instant (vz interpolated linearly between samples; a run that ends earlier
  uses the whole windows it has). NaN without a landing or a whole window.
- ``flight_active_s``: the time the flight law commanded the wheels (0 without one).
"""

from __future__ import annotations

import math

import numpy as np

from surrogate.sim.kinematics import wheel_centres

__all__ = ["angular_momentum", "pitch_inertia", "flight_metrics", "flight_active_s",
           "FLIGHT_COLUMNS", "LINK_SPIN_INERTIA_KG_M2", "TOUCHDOWN_WINDOW_S",
           "ACCEL_SAMPLE_S"]

FLIGHT_COLUMNS = ("pitch_rate_flight_rad_s", "pitch_rate_flight_mean_rad_s",
                  "touchdown_accel_peak_m_s2", "flight_active_s")
LINK_SPIN_INERTIA_KG_M2 = 1e-6
"""Own pitch inertia of each slider and hub link (:func:`surrogate.sim.model.build_vehicle`)."""
TOUCHDOWN_WINDOW_S = 0.05
ACCEL_SAMPLE_S = 1e-3
NAN = float("nan")


def _bodies(traj, i: int, thd: float | None = None):
    """Masses, world (x, z) positions and velocities of the vehicle's massive bodies at
    sample ``i`` (the right side mirrors the left: each side body counts twice).
    ``thd`` replaces the pitch rate (and zeroes every other velocity) if given."""
    v, g = traj.config.vehicle, traj.geometry
    s = {k: float(traj[k][i]) for k in ("x", "z", "theta", "vx", "vz", "theta_dot", "qfx",
                                        "qfz", "vfx", "vfz", "qrz", "vrz")}
    if thd is not None:
        s.update(vx=0.0, vz=0.0, theta_dot=thd, vfx=0.0, vfz=0.0, vrz=0.0)
    ct, st = math.cos(s["theta"]), math.sin(s["theta"])
    args = (s["x"], s["z"], s["vx"], s["vz"], s["theta_dot"], ct, st, s["qfx"])
    rest = (s["qrz"], s["vrz"], g.front_attach_x_m, g.front_attach_z_m, g.rear_attach_x_m,
            g.rear_attach_z_m)
    fx, fz, vfx, vfz, rx, rz, vrx, vrz = wheel_centres(*args, s["qfz"], s["vfx"], s["vfz"],
                                                       *rest)
    sx, sz, vsx, vsz = wheel_centres(*args, 0.0, s["vfx"], 0.0, *rest)[:4]
    unsprung = 2.0 * (v.hub_mass_kg + v.wheel_mass_kg)
    m = np.array([v.chassis_mass_kg, 2.0 * v.slider_mass_kg, unsprung, unsprung])
    pos = np.array([[s["x"], s["z"]], [sx, sz], [fx, fz], [rx, rz]])
    vel = np.array([[s["vx"], s["vz"]], [vsx, vsz], [vfx, vfz], [vrx, vrz]])
    return m, pos, vel, s["theta_dot"]


def _spin_coeffs(cfg):
    """(pitch inertia that turns with the chassis, spin inertia per rad/s of ω̄)."""
    v, d = cfg.vehicle, cfg.drive
    rigid = (v.chassis_pitch_inertia_kg_m2 + d.rotor_inertia_kg_m2
             + 6.0 * LINK_SPIN_INERTIA_KG_M2 + 4.0 * v.wheel_inertia_kg_m2)
    return rigid, 4.0 * v.wheel_inertia_kg_m2 + d.gear_direction * d.gear_ratio \
        * d.rotor_inertia_kg_m2


def _about_com(m, pos, vel) -> tuple[float, np.ndarray]:
    mt = m.sum()
    rc, vc = m @ pos / mt, m @ vel / mt
    rr, vv = pos - rc, vel - vc
    return float(np.sum(m * (rr[:, 1] * vv[:, 0] - rr[:, 0] * vv[:, 1]))), vc


def angular_momentum(traj, i: int) -> float:
    """The vehicle's angular momentum about its CoM, about +y (kg m²/s), at sample ``i``.

    The bodies' orbital momentum (chassis, front sliders, hubs with their wheels) plus
    the spins: chassis, sliders and hubs at θ̇, each wheel at θ̇ + ω (its own inertia
    I_w), the rotor at θ̇ + s G ω̄ (I_r). Plus the chassis impulse the drivetrain's
    one-step-late correction still owes, c (ω̄_i − ω̄_(i−1))
    (:mod:`surrogate.sim.drivetrain`), so that the sum is the one that stays constant
    in flight. Positive about +y is nose-down.
    """
    cfg = traj.config
    m, pos, vel, thd = _bodies(traj, i)
    orbital, _ = _about_com(m, pos, vel)
    rigid, per_wbar = _spin_coeffs(cfg)
    wbar = 0.5 * (float(traj["wf"][i]) + float(traj["wr"][i]))
    d = cfg.drive
    c = (d.gear_ratio ** 2 - d.gear_direction * d.gear_ratio) * d.rotor_inertia_kg_m2
    w_prev = 0.5 * (float(traj["wf"][i - 1]) + float(traj["wr"][i - 1])) if i > 0 else wbar
    return orbital + rigid * thd + per_wbar * wbar + c * (wbar - w_prev)


def pitch_inertia(traj, i: int) -> float:
    """The whole vehicle's pitch inertia about its CoM (kg m²) in the pose of sample ``i``
    (per unit θ̇, nothing moving relative to the chassis)."""
    m, pos, vel, _ = _bodies(traj, i, thd=1.0)
    orbital, _ = _about_com(m, pos, vel)
    return orbital + _spin_coeffs(traj.config)[0]


def _touchdown_peak(traj, il: int) -> float:
    t, vz = traj["t"], traj["vz"]
    n = int(math.floor((min(t[-1] - t[il], TOUCHDOWN_WINDOW_S) + 1e-12) / ACCEL_SAMPLE_S))
    if n < 1:
        return NAN
    grid = t[il] + ACCEL_SAMPLE_S * np.arange(n + 1)
    return float(np.max(np.abs(np.diff(np.interp(grid, t, vz)))) / ACCEL_SAMPLE_S)


def flight_active_s(traj) -> float:
    """Time the flight law commanded the wheels (s)."""
    return float(np.sum(traj["dt"][traj["flight_active"] > 0.5]))


def flight_metrics(traj, il: int, ia: int) -> dict:
    """The flight columns of a trial that took off at sample ``ia`` and landed at ``il``."""
    cfg, t = traj.config, traj["t"]
    m, pos, vel, _ = _bodies(traj, ia)
    _, vc = _about_com(m, pos, vel)
    w_ground = vc[0] / cfg.vehicle.wheel_radius_m
    keep = angular_momentum(traj, ia) - _spin_coeffs(cfg)[1] * w_ground
    th = traj["theta"]
    return {
        "pitch_rate_flight_rad_s": float(-keep / pitch_inertia(traj, ia)),
        "pitch_rate_flight_mean_rad_s": -float(th[il] - th[ia]) / float(t[il] - t[ia]),
        "touchdown_accel_peak_m_s2": _touchdown_peak(traj, il),
    }
