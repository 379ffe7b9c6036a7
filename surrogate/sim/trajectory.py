"""What one trial is and what it records: :class:`Trial` and :class:`Trajectory`."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from surrogate.sim.config import SimConfig

__all__ = ["Trial", "Trajectory", "RECORD_FIELDS"]

#: Recorded per step (SI; pybullet's sign conventions, see :mod:`surrogate.sim.model`).
#: ``dt`` is the step that follows the sample; ``*_edge`` flags and ``n_*_edge`` forces
#: are contacts with the obstacle's front face or front corner (the collisions);
#: ``airborne`` is 1 when no wheel touches the terrain; ``strike`` when a chassis
#: corner is below the terrain surface; ``cav_ns_mm`` the front damping acting;
#: ``tau_front`` and ``tau_rear`` the torque applied to each front and each rear wheel
#: (N m, after the motor line at that axle's speed); ``flight_active`` is 1 while the
#: flight law commands the wheels (:mod:`surrogate.sim.flightloop`).
RECORD_FIELDS = (
    "t", "x", "z", "theta", "vx", "vz", "theta_dot",
    "qfx", "qfz", "vfx", "vfz", "wf", "qrz", "vrz", "wr",
    "tau_front", "tau_rear", "n_front_obs", "n_rear_obs", "n_front_ground", "n_rear_ground",
    "front_obs", "rear_obs", "dt", "front_edge", "rear_edge", "n_front_edge", "n_rear_edge",
    "airborne", "strike", "cav_ns_mm", "flight_active",
)
FIELD_INDEX = {name: i for i, name in enumerate(RECORD_FIELDS)}


@dataclass(frozen=True)
class Trial:
    """The factors of one trial (validated by :func:`surrogate.sim.validate_trial`)."""

    ho_m: float
    vc_m_s: float
    cav_ns_mm: float
    tau_nm: float | None = None  # None: hold-speed policy during [t1, t2]


@dataclass
class Trajectory:
    """Recorded time series of one trial plus the geometry needed to read it."""

    data: np.ndarray  # shape (n_steps, len(RECORD_FIELDS))
    trial: Trial
    config: SimConfig
    x0_m: float
    x1_m: float
    geometry: object  # VehicleGeometry
    events: dict = field(default_factory=dict)
    status: str = "ok"
    message: str = ""

    def __getitem__(self, name: str) -> np.ndarray:
        return self.data[:, FIELD_INDEX[name]]
