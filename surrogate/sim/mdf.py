"""A trial's time series as an MDF4 file (ASAM MDF 4.10), for CANape, INCA or asammdf.

:func:`write_mdf` writes every recorded signal of a :class:`~surrogate.sim.Trajectory`
as one channel with an engineering name and its unit (:data:`CHANNELS`), a few derived
signals in degrees and m/s (:data:`DERIVED_CHANNELS`), all against the time master
channel ``time`` (s). The simulator's step size varies, so the master holds the true
time of every step, not a fixed rate. The data blocks are deflated (lossless). The
file's header comment carries the trial's factors and metrics as common properties
(``<tree name="factors">``, ``<tree name="metrics">``). The file is written
atomically: a refused path leaves nothing behind.

asammdf is an optional dependency (``pip install 'surrogate[mdf]'``), imported on
first use.

Examples
--------
>>> CHANNELS["theta"]
('chassis_pitch_joint', 'rad', 'pitch joint angle of the chassis (positive nose-down)')
>>> [name for name, _unit, _f, _doc in DERIVED_CHANNELS][:2]
['pitch', 'pitch_rate']
"""

from __future__ import annotations

import io
import math
import os
from pathlib import Path

import numpy as np

from surrogate.errors import InputError

__all__ = ["CHANNELS", "DERIVED_CHANNELS", "FLAG_FIELDS", "MASTER_NAME", "write_mdf",
           "mdf_bytes", "require_asammdf", "check_mdf_path"]

#: The time master channel's name (asammdf's); its unit is s.
MASTER_NAME = "time"

#: Recorded field -> (channel name, unit, description); every field but ``t`` (the master).
CHANNELS = {
    "x": ("chassis_x", "m", "chassis position forward"),
    "z": ("chassis_z", "m", "chassis height"),
    "theta": ("chassis_pitch_joint", "rad", "pitch joint angle of the chassis "
              "(positive nose-down)"),
    "vx": ("chassis_vx", "m/s", "chassis velocity forward"),
    "vz": ("chassis_vz", "m/s", "chassis velocity upward"),
    "theta_dot": ("chassis_pitch_joint_rate", "rad/s", "pitch joint rate of the chassis "
                  "(positive nose-down)"),
    "qfx": ("front_wheel_dx", "m", "front wheel longitudinal position relative to C_p "
            "(<= 0 when the suspension shortens)"),
    "qfz": ("front_wheel_dz", "m", "front hub compression from the droop stop"),
    "vfx": ("front_wheel_dx_rate", "m/s", "front wheel longitudinal velocity relative to C_p"),
    "vfz": ("front_wheel_dz_rate", "m/s", "front hub compression rate"),
    "wf": ("front_wheel_speed", "rad/s", "front wheel rate (positive rolls forward)"),
    "qrz": ("rear_wheel_dz", "m", "rear hub compression from the droop stop"),
    "vrz": ("rear_wheel_dz_rate", "m/s", "rear hub compression rate"),
    "wr": ("rear_wheel_speed", "rad/s", "rear wheel rate (positive rolls forward)"),
    "tau_front": ("front_wheel_torque", "N m", "torque applied to each front wheel"),
    "tau_rear": ("rear_wheel_torque", "N m", "torque applied to each rear wheel"),
    "n_front_obs": ("front_obstacle_normal_force", "N", "front wheel normal force from the "
                    "obstacle"),
    "n_rear_obs": ("rear_obstacle_normal_force", "N", "rear wheel normal force from the "
                   "obstacle"),
    "n_front_ground": ("front_ground_normal_force", "N", "front wheel normal force from the "
                       "ground"),
    "n_rear_ground": ("rear_ground_normal_force", "N", "rear wheel normal force from the "
                      "ground"),
    "front_obs": ("front_obstacle_contact", "", "1 while the front wheel touches the obstacle"),
    "rear_obs": ("rear_obstacle_contact", "", "1 while the rear wheel touches the obstacle"),
    "dt": ("step_size", "s", "simulator step that follows the sample"),
    "front_edge": ("front_edge_contact", "", "1 while the front wheel touches the obstacle's "
                   "front face or corner"),
    "rear_edge": ("rear_edge_contact", "", "1 while the rear wheel touches the obstacle's "
                  "front face or corner"),
    "n_front_edge": ("front_edge_normal_force", "N", "front wheel normal force from the "
                     "obstacle's front face or corner"),
    "n_rear_edge": ("rear_edge_normal_force", "N", "rear wheel normal force from the "
                    "obstacle's front face or corner"),
    "airborne": ("airborne", "", "1 when no wheel touches the terrain"),
    "strike": ("chassis_strike", "", "1 when a chassis corner is below the terrain surface"),
    "cav_ns_mm": ("front_damping", "Ns/mm", "front longitudinal damping c_AV acting"),
    "flight_active": ("flight_law_active", "", "1 while the flight law commands the wheels"),
}

#: Fields that are 0/1 flags: written as uint8 channels.
FLAG_FIELDS = frozenset({"front_obs", "rear_obs", "front_edge", "rear_edge", "airborne",
                         "strike", "flight_active"})


def _pitch_deg(traj):
    return -np.degrees(traj["theta"])


def _pitch_rate_deg_s(traj):
    return -np.degrees(traj["theta_dot"])


def _speed_m_s(traj):
    return np.hypot(traj["vx"], traj["vz"])


def _accel_x_m_s2(traj):
    t = traj["t"]
    return np.gradient(traj["vx"], t) if t.size > 1 else np.zeros_like(t)


#: Derived channels: (name, unit, function of the trajectory, description).
DERIVED_CHANNELS = (
    ("pitch", "deg", _pitch_deg, "chassis pitch (positive nose-up)"),
    ("pitch_rate", "deg/s", _pitch_rate_deg_s, "chassis pitch rate (positive nose-up)"),
    ("chassis_speed", "m/s", _speed_m_s, "chassis speed (magnitude of vx, vz)"),
    ("chassis_accel_x", "m/s^2", _accel_x_m_s2, "chassis acceleration forward (finite "
     "difference of chassis_vx)"),
)


def require_asammdf(option: str = "MDF4 output"):
    """The asammdf module, or a one-line :class:`InputError` naming the fix."""
    try:
        import asammdf
    except ImportError:
        raise InputError(f"{option} needs the package asammdf, which is not installed; "
                         "install it with pip install 'surrogate[mdf]'") from None
    return asammdf


def _text(value) -> str:
    if isinstance(value, float):
        return "nan" if math.isnan(value) else repr(value)
    return str(value)


def _header_xml(description: str, trees: dict[str, dict]) -> str:
    import xml.etree.ElementTree as ET

    root = ET.Element("HDcomment")
    ET.SubElement(root, "TX").text = description
    common = ET.SubElement(root, "common_properties")
    for tree_name, values in trees.items():
        tree = ET.SubElement(common, "tree", name=tree_name)
        for key, value in values.items():
            ET.SubElement(tree, "e", name=str(key)).text = _text(value)
    return ET.tostring(root, encoding="unicode")


_FACTOR_KEYS = frozenset({"ho_m", "vc_m_s", "cav_ns_mm", "tau_nm", "torque_policy"})


def _factors(traj) -> dict:
    t = traj.trial
    return {"ho_m": t.ho_m, "vc_m_s": t.vc_m_s, "cav_ns_mm": t.cav_ns_mm,
            "tau_nm": "hold-speed" if t.tau_nm is None else t.tau_nm}


def mdf_bytes(trajectory, metrics: dict | None = None, properties: dict | None = None,
              description: str = "") -> bytes:
    """The MDF4 file of one trial, as bytes (see :func:`write_mdf`)."""
    asammdf = require_asammdf()
    if metrics is None:
        from surrogate.sim.metrics import compute_metrics

        metrics = compute_metrics(trajectory)
    t = np.asarray(trajectory["t"], float)
    signals = []
    for field, (name, unit, doc) in CHANNELS.items():
        x = np.asarray(trajectory[field])
        x = (x > 0.5).astype(np.uint8) if field in FLAG_FIELDS else x.astype(float)
        signals.append(asammdf.Signal(x, t, name=name, unit=unit, comment=doc))
    for name, unit, fn, doc in DERIVED_CHANNELS:
        signals.append(asammdf.Signal(np.asarray(fn(trajectory), float), t, name=name,
                                      unit=unit, comment=doc))
    mdf = asammdf.MDF(version="4.10")
    try:
        mdf.append(signals, comment="obstacle crossing trial (variable step; surrogate.sim)")
        mdf.header.comment = _header_xml(
            description or "Obstacle crossing trial of the surrogate simulator",
            {"factors": _factors(trajectory), **({"trial": properties} if properties else {}),
             "metrics": {k: v for k, v in metrics.items() if k not in _FACTOR_KEYS}})
        mdf.header.subject = "obstacle crossing trial"
        buf = io.BytesIO()
        mdf.save(buf, overwrite=True, compression=2)  # transposed deflate: lossless
    finally:
        mdf.close()
    return buf.getvalue()


def write_mdf(trajectory, path, metrics: dict | None = None, properties: dict | None = None,
              description: str = "", option: str = "--mdf") -> Path:
    """Write one trial's time series as an MDF4 file, atomically.

    Parameters
    ----------
    trajectory : Trajectory
        The recorded trial (``CrossingResult.trajectory``).
    path : str or Path
        The file to write (``.mf4``); its directory must exist.
    metrics : dict, optional
        The trial's metrics (default: computed from the trajectory).
    properties : dict, optional
        More about the trial (say, the controller), kept as ``<tree name="trial">``.
    description : str, optional
        The header comment's text.
    option : str
        The option named by an error.

    Returns
    -------
    Path
        The file written.

    Raises
    ------
    InputError
        ``path`` does not end in .mf4, names a directory or cannot be written, or
        asammdf is not installed; nothing is written.
    """
    from surrogate._atomic import write_text

    path = Path(path)
    check_mdf_path(path, option)
    return write_text(path, mdf_bytes(trajectory, metrics, properties, description))


def check_mdf_path(path, option: str = "--mdf") -> None:
    """Refuse a path that is not an ``.mf4`` file in an existing directory, before any work."""
    from surrogate._paths import check_name_length

    p = Path(path)
    check_name_length(p, option)
    if p.suffix.lower() != ".mf4":
        raise InputError(f"{option} must name an .mf4 file, got {str(path)!r}; pass e.g. "
                         "trial.mf4")
    if p.is_dir():
        raise InputError(f"{option} {str(path)!r} is a directory; name a file such as "
                         "trial.mf4")
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        raise InputError(f"{option}: directory {str(parent)!r} of {str(path)!r} does not "
                         "exist; create it first")
    if not os.access(parent, os.W_OK):
        raise InputError(f"{option}: directory {str(parent)!r} of {str(path)!r} is not "
                         "writable; choose a directory you can write to")
