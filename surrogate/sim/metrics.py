"""Crossing metrics as pure functions of a recorded :class:`Trajectory`.

Definitions (paper section 2.1, Figures 5-8, made precise; see
:mod:`surrogate.sim.events` for the instants):

- ``t1``: first contact of a front wheel with the obstacle (any face or corner).
- ``t2_contact``: first instant after t1 at which a rear wheel touches the
  obstacle or its centre passes the obstacle's front face.
- ``t2``: the end of the rear wheel's collision, the start of the ballistic
  phase: the first instant from t2_contact on from which the normal force
  between the rear wheel and the obstacle's front face or front corner stays
  zero for ``solver.collision_gap_s`` (1 ms), or to the end of the run.
- ``t3``: apogee, the time of the highest chassis CoG between t2 and the landing.
- ``delta_ec_j``: max - min of the chassis kinetic energy (translation +
  pitch rotation) over [t1, t2].
- ``pitch_rate_t2_rad_s``: chassis pitch rate at t2, nose-up positive.
- ``cdwo_s``: wheel-obstacle contact duration, the time from t1 until the
  longitudinal shortening of the front suspension first reaches
  ``solver.cdwo_fraction`` (99 %) of its maximum in the front collision
  (interpolated between samples). The front collision lasts from t1 until
  t2_contact or until a second collision: the front wheel presses on the
  obstacle's edge anew after a release of at least ``solver.collision_gap_s``,
  its suspension back below half of its largest shortening so far.
  ``t_collision_end_s`` is t1 + CDWO;
  ``front_contact_s`` the measured total time a front wheel touches the obstacle.
- ``dxw_max_m``: maximum rearward wheel-centre travel relative to the chassis
  from the pre-constrained position C_p over [t1, t2]; it exceeds the limit
  8/3 dL only when the wheel reaches its rear stop.
- The landing: the flight is the first interval with no wheel-terrain contact
  that lasts at least ``solver.min_flight_s`` and ends at or after t2;
  ``landing_s`` is the first contact after it by a wheel with the terrain or by
  the chassis (a body strike), ``airborne_s`` the flight's duration,
  ``landing_pitch_deg`` the chassis pitch (nose-up positive, wrapped to
  [-180, 180) deg) at the landing. A
  crossing without flight lands at t2 (``airborne_s = 0``).
- ``max_abs_pitch_deg``: largest pitch magnitude of the run;
  ``tipped_over``: it exceeded ``solver.tip_over_pitch_deg`` (90 deg) at any
  time; ``lands_on_wheels``: the vehicle landed, never tipped over and its
  chassis never reached the terrain.
- ``slip_front_max``, ``slip_rear_max``: the longitudinal slip ratio of the
  front and the rear wheel with the largest magnitude (signed) over [t1, t2],
  over every contact carrying a normal force
  (``surrogate.sim.grip.slip_samples``);
  ``grip_saturated_front``, ``grip_saturated_rear``: at one of them the slip
  velocity reached the friction law's dynamic transition velocity
  (``contact.friction_velocity_mm_s``), where the tangential force is
  mu_d N. No contact in [t1, t2] (or no t1): NaN.
- ``pitch_rate_flight_rad_s``, ``pitch_rate_flight_mean_rad_s``,
  ``touchdown_accel_peak_m_s2``, ``flight_active_s``: the ballistic phase
  (:mod:`surrogate.sim.flightmetrics`), from the flight's take-off and landing.
- ``pitch_rate_ballistic_rad_s``: the paper's δ̇ as the optimiser minimises it:
  ``pitch_rate_flight_rad_s`` where the vehicle flies (the rotation it keeps
  through the flight, whatever the reading at t2), else ``pitch_rate_t2_rad_s``.
"""

from __future__ import annotations

import math

import numpy as np

from surrogate.sim._jit import opt_level
from surrogate.sim.columns import DATASET_COLUMNS
from surrogate.sim.flightmetrics import flight_active_s, flight_metrics
from surrogate.sim.grip import SLIP_MIN_SPEED_M_S, grip_columns, slip_ratio, slip_samples

__all__ = ["compute_metrics", "time_series", "rear_wheel_x", "chassis_kinetic_energy",
           "slip_ratio", "slip_samples", "SLIP_MIN_SPEED_M_S"]

NAN = float("nan")


def chassis_kinetic_energy(traj) -> np.ndarray:
    """Chassis kinetic energy (J) at every recorded step."""
    v = traj.config.vehicle
    return 0.5 * v.chassis_mass_kg * (traj["vx"] ** 2 + traj["vz"] ** 2) + (
        0.5 * v.chassis_pitch_inertia_kg_m2 * traj["theta_dot"] ** 2
    )


def rear_wheel_x(traj) -> np.ndarray:
    """World x of the rear wheel centres (m)."""
    g = traj.geometry
    th = traj["theta"]
    return traj["x"] + np.cos(th) * g.rear_attach_x_m + np.sin(th) * (
        g.rear_attach_z_m + traj["qrz"]
    )


def _first(mask: np.ndarray, start: int = 0) -> int | None:
    idx = np.flatnonzero(mask[start:])
    return int(idx[0]) + start if idx.size else None


def _cdwo_index(t, shortening, front_edge_force, i1, stop, fraction, gap):
    """Fractional sample index at which the front collision's shortening first
    reaches ``fraction`` of its maximum (from its value at t1).

    The front collision lasts from ``i1`` until ``stop`` or until a second
    collision: the front edge force resumes after a release of at least ``gap``
    seconds, with the suspension back below half its largest shortening so far.
    """
    start = i1
    while True:
        end = _collision_end(t[:stop], front_edge_force[:stop], start, gap)
        if end is None:
            break
        again = np.flatnonzero(front_edge_force[end:stop] > 0.0)
        if not again.size:
            break
        k = end + int(again[0])
        if shortening[k] - shortening[i1] < 0.5 * (shortening[i1:k].max() - shortening[i1]):
            stop = k
            break
        start = k
    seg = shortening[i1:stop]
    s0 = seg[0]
    smax = seg.max()
    if not smax > s0:
        return float(i1)
    thr = s0 + fraction * (smax - s0)
    k = int(np.flatnonzero(seg >= thr)[0])
    if k == 0:
        return float(i1)
    a, b = seg[k - 1], seg[k]
    return i1 + k - 1 + (thr - a) / (b - a)


def _collision_end(t, force, start, gap):
    """First index from ``start`` from which ``force`` stays zero for ``gap`` seconds
    (or to the end of the record); None if there is none."""
    zero = force[start:] <= 0.0
    n = zero.size
    i = 0
    while i < n:
        if not zero[i]:
            i += 1
            continue
        j = i
        while j < n and zero[j]:
            j += 1
        if j == n or t[start + j] - t[start + i] >= gap:
            return start + i
        i = j
    return None


def _wrapped_pitch_deg(theta_joint: float) -> float:
    """Nose-up pitch in degrees, wrapped to [-180, 180)."""
    deg = -math.degrees(float(theta_joint))
    return (deg + 180.0) % 360.0 - 180.0


def _interp(x, idx: float) -> float:
    i = int(math.floor(idx))
    f = idx - i
    if f <= 0.0 or i + 1 >= len(x):
        return float(x[min(i, len(x) - 1)])
    return float(x[i] + f * (x[i + 1] - x[i]))


def _landing(traj, t, i2):
    """(index of the landing, index of the take-off) after t2, or (None, None)."""
    air = traj["airborne"] > 0.5
    strike = traj["strike"] > 0.5
    min_flight = traj.config.solver.min_flight_s
    n = len(t)
    i = 0
    while i < n:
        if not air[i]:
            i += 1
            continue
        a = i
        while i < n and air[i] and not strike[i]:
            i += 1
        if i >= n:
            return None, None
        if i >= i2 and (t[i] - t[a] >= min_flight or strike[i]):
            return i, a
        i += 1
    return None, None


def compute_metrics(traj) -> dict:
    """Return one dataset row (keys of ``DATASET_COLUMNS``) for a trajectory."""
    with opt_level():  # its compiled loops compile, when they do, at the step's level
        return _metrics(traj)


def _metrics(traj) -> dict:
    tr, cfg = traj.trial, traj.config
    row = dict.fromkeys(DATASET_COLUMNS, NAN)
    row.update(
        ho_m=tr.ho_m, vc_m_s=tr.vc_m_s, cav_ns_mm=tr.cav_ns_mm,
        tau_nm=NAN if tr.tau_nm is None else float(tr.tau_nm),
        torque_policy="hold-speed" if tr.tau_nm is None else "constant",
        dxw_limit_m=cfg.vehicle.dxw_limit_m, n_steps=int(traj.data.shape[0]),
        crossed=False, tipped_over=False, dxw_exceeds_limit=False, lands_on_wheels=False,
        message=traj.message, flight_active_s=flight_active_s(traj),
    )
    t = traj["t"]
    if t.size == 0:
        row.update(status="diverged" if traj.status == "diverged" else "failed")
        return row
    tip = math.radians(cfg.solver.tip_over_pitch_deg)
    abs_pitch = np.abs(traj["theta"])
    row["max_abs_pitch_deg"] = float(np.degrees(abs_pitch.max()))
    row["tipped_over"] = bool(abs_pitch.max() > tip)
    xr = rear_wheel_x(traj)
    i1 = _first(traj["front_obs"] > 0.5)
    i2c = None if i1 is None else _first((traj["rear_obs"] > 0.5) | (xr >= traj.x0_m), i1)
    i2 = None if i2c is None else _collision_end(t, traj["n_rear_edge"], i2c,
                                                 cfg.solver.collision_gap_s)
    crossed_idx = _first(xr > traj.x0_m)
    row["crossed"] = bool(crossed_idx is not None and not (
        row["tipped_over"] and _first(abs_pitch > tip) <= crossed_idx))
    if traj.status == "diverged":
        row["status"] = "diverged"
    else:
        row["status"] = "ok" if (row["crossed"] and i2 is not None) else "did-not-cross"
    if i1 is None:
        if not row["message"]:
            row["message"] = "no front-wheel contact with the obstacle"
        return row
    row["t1_s"] = float(t[i1])
    ec = chassis_kinetic_energy(traj)
    shortening = -traj["qfx"]
    front_obs = traj["front_obs"] > 0.5
    row["front_contact_s"] = float(np.sum(traj["dt"][i1:][front_obs[i1:]]))
    tau_f, tau_r = traj["tau_front"], traj["tau_rear"]
    stop = len(t) if i2c is None else i2c + 1
    seg = slice(i1, len(t) if i2 is None else i2 + 1)
    if i2c is not None:
        row["t2_contact_s"] = float(t[i2c])
    if i2 is not None:
        row["t2_s"] = float(t[i2])
        row["pitch_rate_t2_rad_s"] = float(-traj["theta_dot"][i2])
        row["speed_loss_m_s"] = float(tr.vc_m_s - traj["vx"][i2])
        row["delta_ec_j"] = float(ec[seg].max() - ec[seg].min())
        il, ia = _landing(traj, t, i2)
        end = len(t) if il is None else il + 1
        i3 = i2 + int(np.argmax(traj["z"][i2:end]))
        row["t3_s"] = float(t[i3])
        row["apogee_m"] = float(traj["z"][i3])
        if il is not None:
            row["landing_s"] = float(t[il])
            row["airborne_s"] = float(t[il] - t[ia])
            row["landing_pitch_deg"] = _wrapped_pitch_deg(traj["theta"][il])
            row.update(flight_metrics(traj, il, ia))
        elif row["crossed"] and not np.any(traj["airborne"][i2:] > 0.5):
            row["landing_s"] = float(t[i2])
            row["airborne_s"] = 0.0
            row["landing_pitch_deg"] = _wrapped_pitch_deg(traj["theta"][i2])
    # the paper's δ̇ as the optimiser reads it: the rotation kept through the flight
    # where the vehicle flies, else the reading at t2
    fl = row.get("pitch_rate_flight_rad_s", NAN)
    row["pitch_rate_ballistic_rad_s"] = fl if math.isfinite(fl) else row["pitch_rate_t2_rad_s"]
    row["lands_on_wheels"] = bool(
        row["crossed"] and not row["tipped_over"] and math.isfinite(row["landing_s"])
        and not np.any(traj["strike"] > 0.5))
    ice = _cdwo_index(t, shortening, traj["n_front_edge"], i1, stop, cfg.solver.cdwo_fraction,
                      cfg.solver.collision_gap_s)
    t_ce = _interp(t, ice)
    row["t_collision_end_s"] = t_ce
    row["cdwo_s"] = float(t_ce - t[i1])
    row["dxw_max_m"] = float(shortening[seg].max())
    row["dxw_exceeds_limit"] = bool(row["dxw_max_m"] > row["dxw_limit_m"])
    row.update(grip_columns(traj, seg.start, seg.stop))
    row["tau_max_nm"] = float(max(np.max(np.abs(tau_f[seg])), np.max(np.abs(tau_r[seg]))))
    row["tau_mean_nm"] = float(np.average(0.5 * (tau_f[seg] + tau_r[seg]),
                                          weights=traj["dt"][seg]))
    if row["status"] == "did-not-cross" and not row["message"]:
        row["message"] = "rear axle did not pass the obstacle's front face"
    return row


def time_series(traj):
    """Time series of a trial as a :class:`pandas.DataFrame` (units in the column names)."""
    import pandas as pd

    v = traj.config.vehicle
    t = traj["t"]
    vx = traj["vx"]
    accel = np.gradient(vx, t) if t.size > 1 else np.zeros_like(t)
    return pd.DataFrame({
        "t_s": t,
        "x_m": traj["x"],
        "z_m": traj["z"],
        "speed_m_s": np.hypot(vx, traj["vz"]),
        "vx_m_s": vx,
        "ec_j": chassis_kinetic_energy(traj),
        "pe_j": v.chassis_mass_kg * 9.81 * traj["z"],
        "pitch_rad": -traj["theta"],
        "pitch_rate_rad_s": -traj["theta_dot"],
        "accel_x_m_s2": accel,
        "tau_front_nm": traj["tau_front"],
        "tau_rear_nm": traj["tau_rear"],
        "wheel_dx_m": traj["qfx"],
        "wheel_dz_m": traj["qfz"],
        "front_obstacle_contact": traj["front_obs"] > 0.5,
        "rear_obstacle_contact": traj["rear_obs"] > 0.5,
    })
