"""The vehicle's controller as the simulator calls it: open loop, or the anticipatory strategy.

:func:`surrogate.sim.stepper.run_trial` drives every trial through one
:class:`VehicleController`: the damper starts at ``initial_cav_ns_mm``; when the
front wheel is ``detection_distance_m`` from the obstacle, ``decide(vc_m_s,
ho_m)`` is called once and returns the commanded c_AV and τ (None: hold speed),
which the damper follows with a first-order lag of ``damper_time_constant_s``;
every step asks ``wheel_torque(t_s, climbing, rim_speed_m_s, dt_s)`` for the
torque command of the four wheels, which the simulator clips per axle to the
motor line (:class:`~surrogate.control.motor.MotorLine`) at that axle's speed.

- :class:`OpenLoopController`: a DoE trial; its c_AV throughout, never decides,
  its constant τ from t1 to t2 if it has one, else the speed PI.
- :class:`TableController`: the anticipatory strategy of the paper's section 4
  (c_AV at its maximum until detection, then the table's decision from the
  measured hO and vc), rebuilt from a plain :class:`ControllerSpec`.
- :class:`BaselineLookup`: the baseline's decision everywhere (maximum damping,
  hold-speed), run through the same loop.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

from surrogate import paper
from surrogate.control.lookup import Decision
from surrogate.control.speed import SpeedController

__all__ = ["VehicleController", "OpenLoopController", "TableController", "BaselineLookup",
           "ControllerSpec", "DETECTION_DISTANCE_M", "DAMPER_TIME_CONSTANT_S"]

DETECTION_DISTANCE_M = 1.0
"""Default distance ahead of the front wheel at which the obstacle is detected (m)."""

DAMPER_TIME_CONSTANT_S = 0.01
"""Default time constant of the damper's first-order lag (s)."""


class VehicleController(Protocol):
    """What the simulator's ``run_trial`` calls."""

    initial_cav_ns_mm: float
    detection_distance_m: float
    damper_time_constant_s: float

    def decide(self, vc_m_s: float, ho_m: float) -> tuple[float, float | None]:
        """Commanded c_AV (N s/mm) and τ (N m, None: hold speed) at detection."""

    def wheel_torque(self, t_s: float, climbing: bool, rim_speed_m_s: float,
                     dt_s: float) -> float:
        """Torque command (N m) of each wheel at one step (clipped per axle to the motor line)."""


class OpenLoopController:
    """A DoE trial as a controller: its c_AV, and its τ from t1 to t2 or the speed PI.

    Parameters
    ----------
    trial : Trial-like
        ``vc_m_s``, ``cav_ns_mm`` and ``tau_nm`` (None: hold speed).
    drive : DriveConfig-like
        The speed PI's gains and the motor line.
    wheel_radius_m : float
        Wheel radius (the motor line's wheel speed from the rim speed).
    flight_law : FlightLaw, optional
        The law the simulator runs from take-off to touchdown (None: the simulator's
        ``flight`` section decides).
    """

    detection_distance_m = -math.inf
    damper_time_constant_s = 0.0

    def __init__(self, trial, drive, wheel_radius_m: float = paper.WHEEL_RADIUS_M,
                 flight_law=None):
        self.initial_cav_ns_mm = trial.cav_ns_mm
        self.flight_law = flight_law
        self.wheel_torque = SpeedController(drive, trial.vc_m_s, trial.tau_nm,
                                            wheel_radius_m).wheel_torque

    def decide(self, vc_m_s: float, ho_m: float) -> tuple[float, float | None]:
        """Never called: an open-loop trial detects nothing."""
        raise RuntimeError("an open-loop trial takes no decision")


@dataclass(frozen=True)
class ControllerSpec:
    """Everything the anticipatory controller of one trial depends on, as plain values.

    ``z_ho``, ``z_vc`` are the trial's standard-normal draws: the measured
    inputs are ``ho + sigma_ho_m z_ho`` and ``vc + sigma_vc_m_s z_vc``.
    ``lookup`` is ``"python"``, ``"c"`` or ``"baseline"``. ``flight`` is the flight
    law the controller runs from take-off to touchdown: ``""`` none, ``"python"`` the
    table's law as :class:`~surrogate.control.flight.FlightLaw`, ``"c"`` its exported C;
    ``flight_sha256`` the digest of the table's law (part of the trial's key).
    """

    table_sha256: str
    lookup: str
    detection_distance_m: float = DETECTION_DISTANCE_M
    damper_time_constant_s: float = DAMPER_TIME_CONSTANT_S
    initial_cav_ns_mm: float = paper.CAV_MAX_NS_MM
    sigma_ho_m: float = 0.0
    sigma_vc_m_s: float = 0.0
    z_ho: float = 0.0
    z_vc: float = 0.0
    flight: str = ""
    flight_sha256: str = ""

    def to_dict(self) -> dict:
        """The fields as a plain mapping (part of a trial's key in the store; a controller
        without a flight law leaves its flight fields out)."""
        return {k: getattr(self, k) for k in self.__dataclass_fields__
                if self.flight or k not in ("flight", "flight_sha256")}


class BaselineLookup:
    """The baseline's decision at every point: ``cav_ns_mm`` and hold-speed."""

    def __init__(self, cav_ns_mm: float):
        self.cav = float(cav_ns_mm)

    def decide(self, vc_m_s: float, ho_m: float) -> Decision:
        """The baseline's c_AV, hold-speed."""
        return Decision(self.cav, None)


class TableController:
    """The anticipatory controller: one decision from a lookup at detection, then the drive.

    Parameters
    ----------
    spec : ControllerSpec
        Detection distance, damper lag, initial c_AV and the measurement noise.
    lookup : object
        ``lookup.decide(vc_m_s, ho_m) -> Decision``: a ``TableLookup``, the compiled C
        (``surrogate.verify.CLookup``) or a ``BaselineLookup``.
    drive : DriveConfig-like
        The speed PI's gains and the motor line (a decided τ is clamped to the current
        limit; every step's torque to the line at the wheel speed).
    vc_m_s : float
        The speed set-point.
    wheel_radius_m : float
        Wheel radius (the motor line's wheel speed from the rim speed).
    flight_law : FlightLaw, optional
        The law the simulator runs from take-off to touchdown (None: the simulator's
        ``flight`` section decides).

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> drive = SimpleNamespace(speed_kp_nm_s_m=2.0, speed_ki_nm_m=10.0,
    ...                         motor_torque_limit_nm=1.2, brake_torque_limit_nm=None,
    ...                         stall_torque_nm=22.5, no_load_speed_rad_s=243.5)
    >>> look = SimpleNamespace(decide=lambda vc, ho: Decision(0.8, 5.0))
    >>> ctrl = TableController(ControllerSpec("ab", "python"), look, drive, 6.0)
    >>> ctrl.decide(6.0, 0.03)
    (0.8, 1.2)
    >>> ctrl.wheel_torque(0.2, True, 5.0, 0.001)
    1.2
    """

    def __init__(self, spec: ControllerSpec, lookup, drive, vc_m_s: float,
                 wheel_radius_m: float = paper.WHEEL_RADIUS_M, flight_law=None):
        self.spec = spec
        self.flight_law = flight_law
        self.lookup = lookup
        self.detection_distance_m = spec.detection_distance_m
        self.damper_time_constant_s = spec.damper_time_constant_s
        self.initial_cav_ns_mm = spec.initial_cav_ns_mm
        self.torque_limit_nm = drive.motor_torque_limit_nm
        self.drive = SpeedController(drive, vc_m_s, wheel_radius_m=wheel_radius_m)
        self.wheel_torque = self.drive.wheel_torque
        self.measured: tuple[float, float] | None = None

    def decide(self, vc_m_s: float, ho_m: float) -> tuple[float, float | None]:
        """The lookup's decision at the measured point; τ clamped to the motor limit."""
        s = self.spec
        h = ho_m + s.sigma_ho_m * s.z_ho
        v = vc_m_s + s.sigma_vc_m_s * s.z_vc
        self.measured = (v, h)
        d = self.lookup.decide(v, h)
        lim = self.torque_limit_nm
        tau = None if d.tau_nm is None else min(max(d.tau_nm, -lim), lim)
        self.drive.climb_torque_nm = tau
        return d.cav_ns_mm, tau
