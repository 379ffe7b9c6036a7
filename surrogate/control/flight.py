"""The flight law: the wheel torque from take-off to touchdown, from what the vehicle senses.

Airborne, the total angular momentum about the centre of mass is fixed; wheel
torque only moves it between the wheels (with the geared rotor) and the chassis:
throttle spins the wheels up and lifts the nose, braking drops it. The law runs
at a fixed control rate on the IMU's pitch θ (rad, positive nose-down), pitch
rate θ̇ (rad/s), its specific force (m/s², body frame) and the two axles' wheel
speeds (rad/s, relative to the chassis):

- **Take-off** is detected when the magnitude of the specific force stays below
  ``takeoff_accel_m_s2`` for ``debounce_s`` (free fall: the IMU reads ~0);
  the wheel speed at the start of that window is the ground speed ``ω_g`` the
  wheels must return to. **Touchdown** when it exceeds ``landing_accel_m_s2``;
  the law also lets go after ``max_air_s``.
- **Attitude phase** (time in the air below ``recover_after_s``):
  ``τ = kp (θ - θ_target) + kd θ̇``.
- **Recovery phase**: ``τ = -kw (ω̄ - ω_g)``, ω̄ the mean of the two axles'
  speeds: the wheels come back to ground speed before touchdown, so that they
  neither skid nor kick on landing.
- The command is saturated to the motor line (:class:`~surrogate.control.motor.MotorLine`)
  at both axles' measured speeds: the law never asks for a torque the drive
  cannot give at either axle.
- A non-finite pitch, pitch rate or wheel speed in the air gives 0 N m (coast);
  a non-finite specific force leaves the phase as it is.

The arithmetic is float32 operation by operation, as the exported C function
``<prefix>_flight_step`` computes it (:mod:`surrogate.export.cflight`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from surrogate.control.motor import MotorLine

__all__ = ["FlightLawParams", "FlightLaw", "FLIGHT_PARAM_UNITS"]

FLIGHT_PARAM_UNITS = {
    "kp_nm_rad": "N m/rad", "kd_nm_s_rad": "N m s/rad", "pitch_target_rad": "rad",
    "kw_nm_s_rad": "N m s/rad", "recover_after_s": "s", "takeoff_accel_m_s2": "m/s^2",
    "landing_accel_m_s2": "m/s^2", "debounce_s": "s", "max_air_s": "s",
    "control_period_s": "s",
}
"""Unit of each parameter of :class:`FlightLawParams`."""


@dataclass(frozen=True)
class FlightLawParams:
    """The flight law's parameters (see the module docstring for the law)."""

    kp_nm_rad: float = 5.0
    kd_nm_s_rad: float = 1.0
    pitch_target_rad: float = 0.0
    kw_nm_s_rad: float = 0.05
    recover_after_s: float = 0.25
    takeoff_accel_m_s2: float = 3.0
    landing_accel_m_s2: float = 15.0
    debounce_s: float = 0.005
    max_air_s: float = 2.0
    control_period_s: float = 0.001

    def to_dict(self) -> dict:
        """The parameters as a plain mapping."""
        return {f.name: float(getattr(self, f.name)) for f in fields(self)}

    @classmethod
    def from_dict(cls, d) -> FlightLawParams:
        """Parameters from a mapping (missing keys take the defaults)."""
        names = {f.name for f in fields(cls)}
        return cls(**{k: float(v) for k, v in d.items() if k in names})


class FlightLaw:
    """The flight law's state machine; :meth:`step` once per control period.

    Parameters
    ----------
    params : FlightLawParams
    motor : MotorLine
        The drive's torque envelope at one wheel.
    """

    def __init__(self, params: FlightLawParams, motor: MotorLine):
        self.params = params
        self.motor = motor
        self.reset()

    def reset(self) -> None:
        """Back to the ground phase."""
        self.airborne = False
        self.low_s = 0.0
        self.air_s = 0.0
        self.ground_speed_rad_s = 0.0
        self.candidate_rad_s = 0.0

    def step(self, pitch_rad: float, pitch_rate_rad_s: float, accel_x_m_s2: float,
             accel_z_m_s2: float, wheel_front_rad_s: float,
             wheel_rear_rad_s: float) -> tuple[bool, float]:
        """One control period: (whether the law commands the wheels, torque N m per wheel)."""
        p = self.params
        f2 = accel_x_m_s2 * accel_x_m_s2 + accel_z_m_s2 * accel_z_m_s2
        w_mean = 0.5 * (wheel_front_rad_s + wheel_rear_rad_s)
        if math.isfinite(f2):
            if not self.airborne:
                if f2 < p.takeoff_accel_m_s2 ** 2:
                    if self.low_s == 0.0:
                        self.candidate_rad_s = w_mean
                    self.low_s += p.control_period_s
                    if self.low_s >= p.debounce_s:
                        self.airborne, self.air_s = True, 0.0
                        self.ground_speed_rad_s = self.candidate_rad_s
                else:
                    self.low_s = 0.0
            elif f2 > p.landing_accel_m_s2 ** 2 or self.air_s >= p.max_air_s:
                self.airborne, self.low_s = False, 0.0
        if not self.airborne:
            return False, 0.0
        self.air_s += p.control_period_s
        if self.air_s < p.recover_after_s:
            tau = p.kp_nm_rad * (pitch_rad - p.pitch_target_rad) + p.kd_nm_s_rad * pitch_rate_rad_s
        else:
            tau = -p.kw_nm_s_rad * (w_mean - self.ground_speed_rad_s)
        if not math.isfinite(tau + wheel_front_rad_s + wheel_rear_rad_s):
            return True, 0.0
        lo_f, hi_f = self.motor.bounds(wheel_front_rad_s)
        lo_r, hi_r = self.motor.bounds(wheel_rear_rad_s)
        return True, min(max(tau, max(lo_f, lo_r)), min(hi_f, hi_r))
