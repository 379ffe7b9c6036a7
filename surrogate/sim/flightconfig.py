"""The simulator's flight-law and IMU sections, ``[sim.flight]`` and ``[sim.imu]``.

:class:`FlightConfig` carries the parameters of the flight law
(:class:`~surrogate.control.flight.FlightLawParams`, same names and defaults)
and whether the simulator runs it; :class:`ImuConfig` the chassis-mounted IMU
the law reads (:mod:`surrogate.sim.imu`). Both default to the paper's
open-loop simulator: no flight law, an ideal IMU.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

from surrogate._typedconfig import spec
from surrogate.control.flight import FlightLawParams

__all__ = ["FlightConfig", "ImuConfig"]

_LAW = FlightLawParams()


@dataclass(frozen=True)
class FlightConfig:
    """The flight law the simulator runs from take-off to touchdown (off by default).

    When ``enabled``, every trial without a flight law of its own runs
    :class:`~surrogate.control.flight.FlightLaw` with these parameters on the
    IMU's samples; while the law is active its torque replaces the controller's.
    """

    enabled: bool = spec(False, doc="Run the flight law (false: the open-loop simulator).")
    kp_nm_rad: float = spec(_LAW.kp_nm_rad, doc="Attitude gain: wheel torque per rad of "
                            "pitch error (pitch positive nose-down).", range=(0.0, 1e4))
    kd_nm_s_rad: float = spec(_LAW.kd_nm_s_rad, doc="Rate gain: wheel torque per rad/s of "
                              "pitch rate.", range=(0.0, 1e4))
    pitch_target_rad: float = spec(_LAW.pitch_target_rad, doc="Pitch the attitude phase "
                                   "steers to (positive nose-down).", range=(-1.6, 1.6))
    kw_nm_s_rad: float = spec(_LAW.kw_nm_s_rad, doc="Recovery gain: wheel torque per rad/s "
                              "of wheel-speed error from the ground speed.", range=(0.0, 1e3))
    recover_after_s: float = spec(_LAW.recover_after_s, doc="Time in the air after which the "
                                  "law brings the wheels back to ground speed.",
                                  range=(0.0, 10.0))
    takeoff_accel_m_s2: float = spec(_LAW.takeoff_accel_m_s2, doc="Specific-force magnitude "
                                     "below which the IMU reads free fall (take-off).",
                                     range=(0.0, 100.0))
    landing_accel_m_s2: float = spec(_LAW.landing_accel_m_s2, doc="Specific-force magnitude "
                                     "above which the IMU reads touchdown.",
                                     range=(0.0, 1000.0))
    debounce_s: float = spec(_LAW.debounce_s, doc="Time the specific force must stay below "
                             "takeoff_accel_m_s2 before the law declares take-off.",
                             range=(0.0, 1.0))
    max_air_s: float = spec(_LAW.max_air_s, doc="Longest flight after which the law lets go.",
                            range=(0.0, 100.0))
    control_period_s: float = spec(_LAW.control_period_s, doc="The law's control period "
                                   "(1 ms: 1 kHz); a multiple of the simulator's tick, "
                                   "solver.time_step_s / solver.impact_substeps.",
                                   range=(1e-5, 0.1))

    def params(self) -> FlightLawParams:
        """The law's parameters as :class:`~surrogate.control.flight.FlightLawParams`."""
        return FlightLawParams(**{f.name: getattr(self, f.name)
                                  for f in fields(FlightLawParams)})


@dataclass(frozen=True)
class ImuConfig:
    """The chassis-mounted IMU at the CoG that the flight law reads (ideal by default)."""

    sample_rate_hz: float = spec(1000.0, doc="Output data rate; each sample is the mean over "
                                 "its period (the IMU's decimation filter).",
                                 range=(10.0, 1e5))
    latency_s: float = spec(0.0, doc="Delay from a sample's end to its delivery, rounded to "
                            "the nearest whole number of sample periods.", range=(0.0, 1.0))
    pitch_noise_rad: float = spec(0.0, doc="White-noise standard deviation of the pitch.",
                                  range=(0.0, 1.0))
    pitch_rate_noise_rad_s: float = spec(0.0, doc="White-noise standard deviation of the "
                                         "pitch rate.", range=(0.0, 100.0))
    accel_noise_m_s2: float = spec(0.0, doc="White-noise standard deviation of each "
                                   "specific-force axis.", range=(0.0, 1000.0))
    pitch_bias_rad: float = spec(0.0, doc="Constant pitch bias.", range=(-1.0, 1.0))
    pitch_rate_bias_rad_s: float = spec(0.0, doc="Constant pitch-rate bias.",
                                        range=(-100.0, 100.0))
    seed: int = spec(0, doc="Seed of the noise (with the trial's factors: the same trial "
                     "and config draw the same noise).", range=(0, 2**63 - 1))
