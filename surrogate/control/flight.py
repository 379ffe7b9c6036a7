"""The flight law: the wheel torque from take-off to touchdown, from what the vehicle senses.

Airborne, the total angular momentum about the centre of mass is fixed; wheel
torque only moves it between the wheels (with the geared rotor) and the chassis:
throttle spins the wheels up and lifts the nose, braking drops it. The law runs
once per control period ``control_period_s`` on the IMU's pitch θ (rad,
positive nose-down), pitch rate θ̇ (rad/s), its specific force ``(a_x, a_z)``
(m/s², body frame) and the two axles' wheel speeds ``ω_f``, ``ω_r`` (rad/s,
relative to the chassis). Times are counted in control periods: a duration
``T`` is ``n(T) = ceil(T / control_period_s)`` periods (to within 1e-9 of a
period, so 0.005 s at 1 ms is 5).

- **Take-off** is detected when ``a_x² + a_z²`` stays below
  ``takeoff_accel_m_s2²`` for ``max(1, n(debounce_s))`` periods in a row (free
  fall: the IMU reads ~0). The mean wheel speed ``ω̄ = ω_f/2 + ω_r/2`` at the
  first period of that window (or, when it is not finite there, the last finite
  one before it) is the ground speed ``ω_g`` the wheels must return to.
- **Touchdown** when ``a_x² + a_z²`` exceeds ``landing_accel_m_s2²`` (a finite
  reading that overflows single precision counts as above); the law also lets
  go after ``n(max_air_s)`` periods in the air, and then detects no take-off
  before a reading at or above the take-off threshold (it does not re-engage
  in the same flight).
- **Attitude phase** (the first ``n(recover_after_s) - 1`` periods in the air):
  ``τ = kp (θ - θ_target) + kd θ̇``.
- **Recovery phase** (from then to touchdown): ``τ = -kw (ω̄ - ω_g)``: the
  wheels come back to ground speed before touchdown, so that they neither skid
  nor kick on landing.
- The command is saturated to the motor line (``MotorLine`` (``surrogate.control.motor``))
  at both axles' measured speeds: the law never asks for a torque the drive
  cannot give at either axle. A command beyond single precision (±inf)
  saturates like any other.
- **Non-finite readings**: a non-finite specific force leaves the take-off and
  touchdown detection as they are (the periods in the air still count); a
  non-finite wheel speed in the air gives 0 N m unsaturated (the line is
  unknown); a non-finite pitch or pitch rate in the attitude phase, or a
  command that is NaN (``inf - inf`` of huge readings), gives 0 N m saturated
  to the line (coast). When no torque lies in both axles' envelopes (the axles
  turn in opposite directions beyond their no-load speed) the law gives 0 N m.
  The torque is always finite.

**Arithmetic**: every input is rounded to float32 and every operation is
rounded to float32, as the exported C function ``<prefix>_flight_step``
computes it (``surrogate.export.cflight``), with the constants of
:class:`FlightConstants`. The Python twin computes each operation in double and
rounds it to float32 (exact: double holds more than ``2 × 24 + 2`` bits, so the
double rounding of ``+ - ×`` is innocuous), which gives the C's results bit
for bit without numpy's overflow warnings.
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass, fields

from surrogate.checks import finite_number
from surrogate.control.motor import MotorLine
from surrogate.errors import InputError

__all__ = ["FlightLawParams", "FlightLaw", "FlightConstants", "FLIGHT_PARAM_UNITS",
           "period_count"]

FLIGHT_PARAM_UNITS = {
    "kp_nm_rad": "N m/rad", "kd_nm_s_rad": "N m s/rad", "pitch_target_rad": "rad",
    "kw_nm_s_rad": "N m s/rad", "recover_after_s": "s", "takeoff_accel_m_s2": "m/s^2",
    "landing_accel_m_s2": "m/s^2", "debounce_s": "s", "max_air_s": "s",
    "control_period_s": "s",
}
"""Unit of each parameter of :class:`FlightLawParams`."""

_F32 = struct.Struct("<f")
_MAX_PERIODS = 2**31


def f32(x: float) -> float:
    """``x`` rounded to the nearest float32 (±inf beyond its range), as a Python float.

    Examples
    --------
    >>> f32(0.1), f32(1e300), f32(-1e300)
    (0.10000000149011612, inf, -inf)
    """
    try:
        return _F32.unpack(_F32.pack(x))[0]
    except OverflowError:
        return math.copysign(math.inf, x)


def period_count(duration_s: float, period_s: float) -> int:
    """``ceil(duration_s / period_s)`` to within 1e-9 of a period: periods a duration lasts.

    Examples
    --------
    >>> period_count(0.005, 0.001), period_count(0.0051, 0.001), period_count(0.0, 0.001)
    (5, 6, 0)
    """
    return max(0, math.ceil(duration_s / period_s - 1e-9))


@dataclass(frozen=True)
class FlightLawParams:
    """The flight law's parameters (see the module docstring for the law).

    Raises
    ------
    InputError
        A parameter that is not finite in single precision, a negative gain
        or duration, a non-positive control period, a take-off threshold not
        below the landing threshold, or a duration of more than ``2**31``
        control periods.
    """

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

    def __post_init__(self):
        fix = "set it in the flight law's parameters"
        for f in fields(self):
            v = finite_number(getattr(self, f.name), f"flight law {f.name}",
                              -1e30 if f.name == "pitch_target_rad" else 0.0, 1e30, fix)
            object.__setattr__(self, f.name, v)
        if self.control_period_s <= 0.0:
            raise InputError(f"flight law control_period_s must be positive, got "
                             f"{self.control_period_s:g} s; {fix}")
        if not self.takeoff_accel_m_s2 < self.landing_accel_m_s2:
            raise InputError("flight law takeoff_accel_m_s2 must be below landing_accel_m_s2, "
                             f"got {self.takeoff_accel_m_s2:g} and {self.landing_accel_m_s2:g} "
                             f"m/s^2; {fix}")
        for name in ("recover_after_s", "debounce_s", "max_air_s"):
            if getattr(self, name) / self.control_period_s > _MAX_PERIODS - 2:
                raise InputError(f"flight law {name} must last at most 2**31 control periods, "
                                 f"got {getattr(self, name):g} s at {self.control_period_s:g} "
                                 f"s; {fix}")

    def to_dict(self) -> dict:
        """The parameters as a plain mapping."""
        return {f.name: float(getattr(self, f.name)) for f in fields(self)}

    @classmethod
    def from_dict(cls, d) -> FlightLawParams:
        """Parameters from a mapping (missing keys take the defaults; unknown keys are errors)."""
        names = {f.name for f in fields(cls)}
        unknown = sorted(set(d) - names)
        if unknown:
            raise InputError(f"flight law parameter {unknown[0]!r} is not one of "
                             f"{', '.join(sorted(names))}; remove or rename it")
        return cls(**dict(d))


@dataclass(frozen=True)
class FlightConstants:
    """The float32 constants and period counts the law computes with (the C's constants).

    Every float is a float32 value held as a Python float.
    """

    kp: float
    kd: float
    target: float
    neg_kw: float
    takeoff2: float  # takeoff_accel_m_s2 ** 2 (computed in double, rounded)
    landing2: float
    debounce_periods: int
    recover_periods: int
    max_air_periods: int
    tau0: float  # the motor line: stall torque
    neg_tau0: float
    slope: float  # stall torque over no-load speed (N m s/rad)
    lim: float
    neg_brake: float

    @classmethod
    def of(cls, params: FlightLawParams, motor: MotorLine) -> FlightConstants:
        """The constants of ``params`` with the line ``motor``."""
        p, T = params, params.control_period_s
        vals = (motor.tau0, motor.tau0 * motor.inv_w0, motor.lim, motor.brake)
        for name, v in zip(("stall torque", "line slope", "torque limit", "brake limit"), vals,
                           strict=True):
            finite_number(f32(v), f"flight law motor {name}", 0.0, None,
                          "give the drive's line in single-precision range")
        return cls(f32(p.kp_nm_rad), f32(p.kd_nm_s_rad), f32(p.pitch_target_rad),
                   -f32(p.kw_nm_s_rad), f32(p.takeoff_accel_m_s2 ** 2),
                   f32(p.landing_accel_m_s2 ** 2), max(1, period_count(p.debounce_s, T)),
                   period_count(p.recover_after_s, T), period_count(p.max_air_s, T),
                   f32(vals[0]), -f32(vals[0]), f32(vals[1]), f32(vals[2]), -f32(vals[3]))

    def bounds(self, w: float) -> tuple[float, float]:
        """(lowest, highest) torque (N m) of the line at a finite float32 wheel speed ``w``."""
        x = f32(self.slope * w)
        hi = f32(self.tau0 - x)
        lo = f32(self.neg_tau0 - x)
        if hi > self.lim:
            hi = self.lim
        if lo < self.neg_brake:
            lo = self.neg_brake
        if hi < lo:
            if w > 0.0:
                hi = lo
            else:
                lo = hi
        return lo, hi


class FlightLaw:
    """The flight law's state machine; :meth:`step` once per control period.

    Parameters
    ----------
    params : FlightLawParams
    motor : MotorLine
        The drive's torque envelope at one wheel.

    Examples
    --------
    >>> law = FlightLaw(FlightLawParams(debounce_s=0.002), MotorLine(6.0, 242.0, 1.2))
    >>> [law.step(0.1, 0.0, 0.0, 0.0, 100.0, 100.0) for _ in range(3)]
    [(False, 0.0), (True, 0.5), (True, 0.5)]
    >>> law.step(0.1, 0.0, 0.0, 30.0, 100.0, 100.0)  # touchdown
    (False, 0.0)
    """

    def __init__(self, params: FlightLawParams, motor: MotorLine):
        self.params = params
        self.motor = motor
        self.constants = FlightConstants.of(params, motor)
        self.reset()

    def reset(self) -> None:
        """Back to the ground phase, armed, with a ground speed of 0."""
        self.airborne = False
        self.armed = True
        self.low_periods = 0
        self.air_periods = 0
        self.ground_speed_rad_s = 0.0
        self.candidate_rad_s = 0.0

    def step(self, pitch_rad: float, pitch_rate_rad_s: float, accel_x_m_s2: float,
             accel_z_m_s2: float, wheel_front_rad_s: float,
             wheel_rear_rad_s: float) -> tuple[bool, float]:
        """One control period: (whether the law commands the wheels, torque N m per wheel)."""
        c = self.constants
        ax, az = f32(accel_x_m_s2), f32(accel_z_m_s2)
        wf, wr = f32(wheel_front_rad_s), f32(wheel_rear_rad_s)
        w_mean = f32(f32(0.5 * wf) + f32(0.5 * wr))
        w_ok = math.isfinite(w_mean)  # both speeds finite (the halves cannot overflow)
        a_ok = math.isfinite(ax) and math.isfinite(az)
        f2 = f32(f32(ax * ax) + f32(az * az)) if a_ok else 0.0
        if not self.airborne:
            if a_ok:
                self._detect(f2 < c.takeoff2, w_mean, w_ok)
        elif (a_ok and f2 > c.landing2) or self.air_periods >= c.max_air_periods:
            self.airborne, self.armed, self.low_periods = False, False, 0
        if not self.airborne:
            return False, 0.0
        self.air_periods += 1
        if not w_ok:
            return True, 0.0
        if self.air_periods < c.recover_periods:
            p, q = f32(pitch_rad), f32(pitch_rate_rad_s)
            if math.isfinite(p) and math.isfinite(q):
                tau = f32(f32(c.kp * f32(p - c.target)) + f32(c.kd * q))
            else:
                tau = 0.0
        else:
            tau = f32(c.neg_kw * f32(w_mean - self.ground_speed_rad_s))
        if tau != tau:
            tau = 0.0
        lo_f, hi_f = c.bounds(wf)
        lo_r, hi_r = c.bounds(wr)
        lo = lo_f if lo_f > lo_r else lo_r
        hi = hi_f if hi_f < hi_r else hi_r
        if hi < lo:
            return True, 0.0
        if tau < lo:
            tau = lo
        if tau > hi:
            tau = hi
        return True, tau

    def _detect(self, low: bool, w_mean: float, w_ok: bool) -> None:
        """Take-off detection on the ground from one finite specific-force reading."""
        if not low:
            self.armed, self.low_periods = True, 0
            if w_ok:
                self.candidate_rad_s = w_mean
            return
        if not self.armed:
            return
        if self.low_periods == 0 and w_ok:
            self.candidate_rad_s = w_mean
        self.low_periods += 1
        if self.low_periods >= self.constants.debounce_periods:
            self.airborne, self.air_periods, self.low_periods = True, 0, 0
            self.ground_speed_rad_s = self.candidate_rad_s
