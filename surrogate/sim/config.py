"""The simulator's configuration: one frozen, typed dataclass tree.

Every parameter that the paper does not fix has a documented default for a
small high-speed 4WD vehicle (about 1:8 scale, 4.3 kg). Units are in the
names. Contact parameters keep the paper's Adams units (N/mm, Ns/mm, mm,
mm/s) because that is how Table 1 gives them; they are converted to SI in
one place (:mod:`surrogate.sim.contact`).
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

from surrogate._typedconfig import ConfigMapping, read_toml, spec
from surrogate.crossing_table import MOTOR_TORQUE_LIMIT_NM
from surrogate.errors import InputError
from surrogate.paper import COG_HEIGHT_M, WHEEL_RADIUS_M
from surrogate.sim.flightconfig import FlightConfig, ImuConfig

__all__ = [
    "VehicleConfig",
    "ContactConfig",
    "DriveConfig",
    "SolverConfig",
    "ObstacleConfig",
    "FlightConfig",
    "ImuConfig",
    "SimConfig",
    "load_sim_config",
]

GRAVITY_M_S2 = 9.81


@dataclass(frozen=True)
class VehicleConfig:
    """Geometry, masses and suspension of the vehicle (planar model, 4 wheels)."""

    wheel_radius_m: float = spec(WHEEL_RADIUS_M, doc="Wheel radius (paper: 0.0745 m).",
                                  range=(0.01, 1.0))
    cog_height_m: float = spec(
        COG_HEIGHT_M,
        doc="Chassis CoG height at static equilibrium on flat ground (paper: 0.13 m).",
        range=(0.02, 2.0),
    )
    chassis_mass_kg: float = spec(3.0, doc="Sprung chassis mass.", range=(0.1, 1000.0))
    chassis_length_m: float = spec(0.40, doc="Chassis box length.", range=(0.05, 5.0))
    chassis_height_m: float = spec(0.06, doc="Chassis box height.", range=(0.005, 2.0))
    chassis_width_m: float = spec(0.20, doc="Chassis box width (visual only).", range=(0.01, 5.0))
    chassis_pitch_inertia_kg_m2: float = spec(
        0.041, doc="Chassis pitch inertia about its CoG (box: m(L^2+H^2)/12).",
        range=(1e-5, 1000.0),
    )
    wheelbase_m: float = spec(0.32, doc="Front to rear axle distance at C_p.", range=(0.05, 5.0))
    cog_to_front_axle_m: float = spec(
        0.16, doc="Horizontal CoG to front axle distance at C_p.", range=(0.0, 5.0)
    )
    track_m: float = spec(
        0.24, doc="Left to right wheel distance (visual only).", range=(0.02, 5.0)
    )
    wheel_mass_kg: float = spec(0.20, doc="Mass of one wheel with tyre.", range=(0.005, 100.0))
    wheel_inertia_kg_m2: float = spec(
        5.5e-4, doc="Spin inertia of one wheel (solid disc: m r^2 / 2).", range=(1e-7, 10.0)
    )
    hub_mass_kg: float = spec(
        0.10, doc="Hub carrier moving vertically with each wheel.", range=(0.001, 100.0)
    )
    slider_mass_kg: float = spec(
        0.05, doc="Front longitudinal stage (moves with the wheel longitudinally).",
        range=(0.001, 100.0),
    )
    suspension_stiffness_n_mm: float = spec(
        2.26, doc="Spring stiffness of every suspension cylinder (paper: 2.26 N/mm).",
        range=(0.01, 1000.0),
    )
    vertical_damping_ns_mm: float = spec(
        0.05, doc="Vertical damping at each wheel (about 0.6 of critical).", range=(0.0, 100.0)
    )
    vertical_stroke_m: float = spec(
        0.030, doc="Vertical wheel travel from the droop stop to the bump stop.",
        range=(0.001, 1.0),
    )
    cylinder_stroke_m: float = spec(
        0.015, doc="Stroke dL of the front longitudinal cylinder.", range=(0.001, 1.0)
    )
    wheel_to_cylinder_ratio: float = spec(
        8.0 / 3.0,
        doc="Wheel-centre travel per unit of cylinder travel (paper: 8/3). The cylinder's "
        "spring and damper act on the wheel through the square of this ratio.",
        range=(0.1, 20.0),
    )
    cylinder_preload_m: float = spec(
        0.005, doc="Cylinder spring compression at C_p, pushing the wheel on its front stop.",
        range=(0.0, 1.0),
    )
    bump_stop_stiffness_n_mm: float = spec(
        200.0, doc="Stiffness of every bump stop (linear, one-sided).", range=(1.0, 1e5)
    )
    bump_stop_damping_ns_mm: float = spec(
        0.2, doc="Damping of every bump stop while engaged.", range=(0.0, 100.0)
    )

    # Derived quantities (SI) ------------------------------------------------
    @property
    def total_mass_kg(self) -> float:
        return self.chassis_mass_kg + 2 * self.slider_mass_kg + 4 * (
            self.hub_mass_kg + self.wheel_mass_kg
        )

    @property
    def dxw_limit_m(self) -> float:
        """Wheel-centre longitudinal travel limit 8/3 dL (the paper's constraint)."""
        return self.wheel_to_cylinder_ratio * self.cylinder_stroke_m

    @property
    def cog_to_rear_axle_m(self) -> float:
        return self.wheelbase_m - self.cog_to_front_axle_m

    def spring_loads_n(self) -> tuple[float, float]:
        """Static vertical spring load of one front and one rear corner."""
        wc = self.chassis_mass_kg * GRAVITY_M_S2
        front = 0.5 * wc * self.cog_to_rear_axle_m / self.wheelbase_m
        front += self.slider_mass_kg * GRAVITY_M_S2
        rear = 0.5 * wc * self.cog_to_front_axle_m / self.wheelbase_m
        return front, rear

    def static_sag_m(self) -> tuple[float, float]:
        """Analytic static compression of a front and a rear vertical spring."""
        k = self.suspension_stiffness_n_mm * 1e3
        f, r = self.spring_loads_n()
        return f / k, r / k

    def tyre_loads_n(self) -> tuple[float, float]:
        """Static ground load of one front and one rear wheel."""
        f, r = self.spring_loads_n()
        unsprung = (self.hub_mass_kg + self.wheel_mass_kg) * GRAVITY_M_S2
        return f + unsprung, r + unsprung


@dataclass(frozen=True)
class ContactConfig:
    """Wheel-ground and wheel-obstacle contact: Adams IMPACT + friction (paper Table 1)."""

    stiffness_n_mm: float = spec(1000.0, doc="IMPACT stiffness k (N/mm^e).", range=(1e-3, 1e7))
    exponent: float = spec(1.1, doc="IMPACT force exponent e.", range=(1.0, 3.0))
    damping_ns_mm: float = spec(10.0, doc="IMPACT maximum damping c_max.", range=(0.0, 1e5))
    penetration_mm: float = spec(
        0.01, doc="IMPACT penetration d at which damping reaches c_max.", range=(1e-6, 100.0)
    )
    mu_static: float = spec(1.0, doc="Static friction coefficient.", range=(0.0, 5.0))
    mu_dynamic: float = spec(0.95, doc="Dynamic friction coefficient.", range=(0.0, 5.0))
    stiction_velocity_mm_s: float = spec(
        1500.0, doc="Stiction transition velocity vs.", range=(1e-3, 1e6)
    )
    friction_velocity_mm_s: float = spec(
        4000.0, doc="Friction transition velocity vd (> vs).", range=(1e-3, 1e6)
    )


# The default drive: a 1:8-scale brushless class (see docs/physics.rst, "The drive").
DRIVE_KV_RPM_V = 2200.0
"""Motor speed constant kV (rpm/V): a 4-pole 1:8 inrunner (Castle 1515-2200 class)."""
DRIVE_BATTERY_V = 14.8
"""Battery voltage: a 4S LiPo at its nominal 3.7 V per cell."""
DRIVE_GEAR_RATIO = 14.0
"""Rotor to wheel reduction (pinion/spur times the diffs): 1:8 truggies run 12-17:1."""
DRIVE_MOTOR_RESISTANCE_OHM = 0.010
"""Phase-to-phase winding resistance of that motor class (5-12 mOhm)."""
DRIVE_ESC_CURRENT_LIMIT_A = 79.0
"""The ESC's motor-current limit (a setting; 1:8 ESCs are rated 100-200 A continuous)."""
DRIVE_KT_NM_A = 60.0 / (2.0 * math.pi * DRIVE_KV_RPM_V)
"""Motor torque constant Kt = 60 / (2 pi kV) (N m/A)."""
_MOTOR_NO_LOAD_RAD_S = DRIVE_KV_RPM_V * DRIVE_BATTERY_V * 2.0 * math.pi / 60.0
NO_LOAD_SPEED_RAD_S = _MOTOR_NO_LOAD_RAD_S / DRIVE_GEAR_RATIO
"""Default no-load wheel speed kV V / G: 243.5 rad/s (18.1 m/s at the rim)."""
STALL_TORQUE_NM = (DRIVE_KT_NM_A * DRIVE_BATTERY_V / DRIVE_MOTOR_RESISTANCE_OHM
                   * DRIVE_GEAR_RATIO / 4.0)
"""Default stall torque per wheel Kt (V/R) G / 4: 22.5 N m (the four wheels share it)."""
ROTOR_INERTIA_KG_M2 = 3.3e-6
"""Default rotor inertia: 33 g cm^2, a 36-40 mm 4-pole inrunner rotor (see DriveConfig)."""


@dataclass(frozen=True)
class DriveConfig:
    """The drive: one motor to the four wheels (gearbox, open diffs) and its speed controller.

    Every torque the simulator applies to a wheel passes through the motor's
    four-quadrant line (:class:`surrogate.control.motor.MotorLine`) at that axle's
    speed. Defaults: a 2200 kV 4-pole inrunner on a 4S LiPo (14.8 V) through a
    14:1 reduction to 0.0745 m wheels: no-load rim speed 18.1 m/s, 15 m/s at 83 %
    of it (measured RC top speeds run at 75-85 % of the computed no-load speed).
    """

    motor_torque_limit_nm: float = spec(
        MOTOR_TORQUE_LIMIT_NM, doc="Torque of the ESC's current limit at one wheel, "
        "Kt I_lim G / 4 (79 A, Kt = 60/(2 pi 2200) N m/A, G = 14: 1.2 N m).",
        range=(0.0, 1000.0),
    )
    brake_torque_limit_nm: float = spec(
        MOTOR_TORQUE_LIMIT_NM, doc="Braking torque of the ESC's braking-current limit at one "
        "wheel (default: the current limit's 1.2 N m, braking current = motor current); "
        "braking at speed is not reduced by the back-EMF.", range=(0.0, 1000.0),
    )
    no_load_speed_rad_s: float = spec(
        NO_LOAD_SPEED_RAD_S, doc="Wheel speed at which the forward torque reaches zero, "
        "kV V / G (2200 rpm/V x 14.8 V / 14: 243.5 rad/s).", range=(1.0, 1e5),
    )
    stall_torque_nm: float = spec(
        STALL_TORQUE_NM, doc="Stall torque at one wheel without the current limit, "
        "Kt (V / R) G / 4 (R = 10 mOhm: 22.5 N m).", range=(1e-3, 1e5),
    )
    rotor_inertia_kg_m2: float = spec(
        ROTOR_INERTIA_KG_M2, doc="Motor rotor inertia about its axis (parallel to the "
        "axles): 33 g cm^2, the class of 36-40 mm 4-pole inrunners (a steel and magnet "
        "cylinder 18 mm x 45 mm gives 3.6e-6 kg m^2). 0: no drivetrain inertia.",
        range=(0.0, 1.0),
    )
    gear_ratio: float = spec(
        DRIVE_GEAR_RATIO, doc="Rotor turns per turn of the mean wheel, G (1:8 truggies: "
        "12-17).", range=(1.0, 1000.0),
    )
    gear_direction: int = spec(
        -1, doc="Direction s of the gear train: the rotor turns at s G times the mean "
        "wheel speed (-1: a motor parallel to the axles through one pinion-spur mesh "
        "turns against the wheels).", choices=(-1, 1),
    )
    speed_kp_nm_s_m: float = spec(
        1.5, doc="Proportional gain: wheel torque per m/s of speed error.", range=(0.0, 1e4)
    )
    speed_ki_nm_m: float = spec(
        15.0, doc="Integral gain: wheel torque per m of integrated speed error.",
        range=(0.0, 1e6),
    )

    @property
    def reflected_inertia_kg_m2(self) -> float:
        """Rotor inertia seen by the four wheels together, G^2 I_r (G^2 I_r / 4 per wheel)."""
        return self.gear_ratio ** 2 * self.rotor_inertia_kg_m2

    def no_load_rim_speed_m_s(self, wheel_radius_m: float) -> float:
        """Rim speed at the no-load wheel speed (m/s)."""
        return self.no_load_speed_rad_s * wheel_radius_m


@dataclass(frozen=True)
class ObstacleConfig:
    """The step obstacle: a rectangular bar across the lane."""

    depth_m: float = spec(1.0, doc="Obstacle length along the lane.", range=(0.01, 100.0))
    run_in_s: float = spec(
        0.03, doc="Time at vc from the start to first contact.", range=(0.005, 10.0)
    )


@dataclass(frozen=True)
class SolverConfig:
    """Time stepping and termination."""

    time_step_s: float = spec(
        1e-4, doc="Base physics time step (rolling on a surface); see impact_substeps and "
        "flight_step_multiple for the steps through impacts and in free flight.",
        range=(1e-7, 1e-2),
    )
    impact_substeps: int = spec(
        20, doc="Steps per time_step_s while a wheel touches (or is about to touch) an "
        "obstacle edge or approaches a surface faster than impact_speed_m_s.",
        range=(1, 1000),
    )
    flight_step_multiple: int = spec(
        1, doc="Free-flight step as a multiple of time_step_s (no terrain within reach of "
        "any wheel).", range=(1, 100),
    )
    ground_step_multiple: int = spec(
        2, doc="Step after t2 while every wheel rolls on flat ground with no obstacle feature "
        "within reach (the run-out), as a multiple of time_step_s.", range=(1, 100),
    )
    ground_run_up_m: float = spec(
        0.1, doc="Before t1, the ground step applies while the front wheel centre is more "
        "than this far before the obstacle's front face (the run-in).", range=(0.0, 100.0),
    )
    impact_speed_m_s: float = spec(
        0.2, doc="Approach speed of a wheel towards a surface above which its contact is "
        "an impact (fine steps).", range=(0.0, 100.0),
    )
    collision_fine_s: float = spec(
        0.03, doc="Steps of at most collision_late_ticks ticks for this long after the "
        "start of each collision (a wheel's contact with the obstacle's front edge after "
        "collision_gap_s without it) while its wheel is pressed on the edge.",
        range=(0.0, 10.0),
    )
    collision_impact_s: float = spec(
        0.002, doc="The first part of each collision's window, at one tick per step (the "
        "impact itself).", range=(0.0, 10.0),
    )
    collision_late_ticks: int = spec(
        2, doc="Longest step, in ticks, in the rest of each collision's window.",
        range=(1, 1000),
    )
    collision_gap_s: float = spec(
        1e-3, doc="A collision ends when its normal force has stayed zero for this long (its "
        "end is the start of that interval, the rear one's is t2): a momentary release "
        "does not end it. For the step sizes a wheel's contact with the obstacle's front "
        "edge (within its radius, whatever the force) that follows this long without one "
        "starts a new collision window.",
        range=(0.0, 1.0),
    )
    mass_matrix_interval_steps: int = spec(
        10, doc="Base steps between updates of the mass matrix used by the implicit contact "
        "forces when no wheel touches the obstacle (every base step while one does).",
        range=(1, 10000),
    )
    max_time_s: float = spec(
        3.0, doc="Simulated time after which a run stops whatever its state.",
        range=(0.01, 100.0),
    )
    min_flight_s: float = spec(
        0.005, doc="Shortest interval without wheel-terrain contact, ending after t2, that "
        "counts as the flight before the landing.", range=(0.0, 10.0),
    )
    settle_s: float = spec(
        0.05, doc="After t2, the run ends once the vehicle has been on the terrain, past the "
        "obstacle's front face, with small pitch rate and vertical speed for this long.",
        range=(0.001, 10.0),
    )
    settle_pitch_rate_rad_s: float = spec(
        2.0, doc="Pitch-rate magnitude below which the vehicle counts as settled.",
        range=(1e-3, 100.0),
    )
    settle_vertical_speed_m_s: float = spec(
        0.2, doc="Vertical-speed magnitude below which the vehicle counts as settled.",
        range=(1e-4, 100.0),
    )
    rest_s: float = spec(
        0.2, doc="After t1, a run whose chassis, suspension, wheel speeds and torque have "
        "not changed for this long has come to rest (stuck against the obstacle) and ends.",
        range=(0.001, 100.0),
    )
    cdwo_fraction: float = spec(
        0.99, doc="CDWO ends when the front suspension's shortening first reaches this "
        "fraction of its maximum in the front collision.", range=(0.5, 1.0),
    )
    tip_over_pitch_deg: float = spec(
        90.0, doc="Pitch magnitude that counts as tipped over.", range=(1.0, 180.0)
    )


@dataclass(frozen=True)
class SimConfig(ConfigMapping):
    """Everything that defines a simulation besides the trial's factors."""

    vehicle: VehicleConfig = field(default_factory=VehicleConfig)
    contact: ContactConfig = field(default_factory=ContactConfig)
    drive: DriveConfig = field(default_factory=DriveConfig)
    obstacle: ObstacleConfig = field(default_factory=ObstacleConfig)
    solver: SolverConfig = field(default_factory=SolverConfig)
    flight: FlightConfig = field(default_factory=FlightConfig)
    imu: ImuConfig = field(default_factory=ImuConfig)

    def __post_init__(self):
        v = self.vehicle
        if v.cog_to_front_axle_m > v.wheelbase_m:
            raise InputError(
                f"vehicle.cog_to_front_axle_m must be <= vehicle.wheelbase_m "
                f"({v.wheelbase_m:g} m), got {v.cog_to_front_axle_m:g}"
            )
        c = self.contact
        if c.friction_velocity_mm_s <= c.stiction_velocity_mm_s:
            raise InputError(
                "contact.friction_velocity_mm_s must be greater than "
                f"contact.stiction_velocity_mm_s ({c.stiction_velocity_mm_s:g}), "
                f"got {c.friction_velocity_mm_s:g}"
            )
        if v.cog_height_m <= v.wheel_radius_m:
            raise InputError(
                f"vehicle.cog_height_m must be above the wheel radius "
                f"({v.wheel_radius_m:g} m), got {v.cog_height_m:g}"
            )
        d = self.drive
        if (d.gear_ratio ** 2 - 1.0) * d.rotor_inertia_kg_m2 >= v.chassis_pitch_inertia_kg_m2:
            raise InputError(
                f"drive.rotor_inertia_kg_m2 x (gear_ratio^2 - 1) must be below "
                f"vehicle.chassis_pitch_inertia_kg_m2 ({v.chassis_pitch_inertia_kg_m2:g}), "
                f"got {(d.gear_ratio ** 2 - 1.0) * d.rotor_inertia_kg_m2:g}; lower the rotor "
                "inertia or the gear ratio")
        sag_f, sag_r = v.static_sag_m()
        if max(sag_f, sag_r) >= v.vertical_stroke_m:
            raise InputError(
                f"vehicle.vertical_stroke_m must exceed the static sag "
                f"({max(sag_f, sag_r):.4g} m), got {v.vertical_stroke_m:g}; "
                "raise the stroke or the suspension stiffness"
            )
        if self.flight.enabled:
            self._check_flight_periods()

    def _check_flight_periods(self):
        """The law's control period and the IMU's sample period are whole numbers of ticks."""
        tick = self.solver.time_step_s / self.solver.impact_substeps
        for name, period in (("flight.control_period_s", self.flight.control_period_s),
                             ("imu.sample_rate_hz", 1.0 / self.imu.sample_rate_hz)):
            n = round(period / tick)
            if n < 1 or abs(n * tick - period) > 1e-9 * period:
                raise InputError(
                    f"{name} must give a period that is a whole number of simulator ticks "
                    f"(solver.time_step_s / solver.impact_substeps = {tick:g} s), got a "
                    f"period of {period:g} s; pick a multiple of {tick:g} s")

    def digest(self) -> str:
        """Stable SHA-256 of the config (part of every trial's key)."""
        blob = json.dumps(self.to_dict(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(blob.encode()).hexdigest()


def load_sim_config(path: str | Path | None = None) -> SimConfig:
    """Load a :class:`SimConfig` from a TOML file (``None``: the defaults).

    The file holds tables ``[vehicle]``, ``[contact]``, ``[drive]``,
    ``[obstacle]``, ``[solver]``, ``[flight]``, ``[imu]``; anything it omits keeps its default.
    """
    if path is None:
        return SimConfig()
    return SimConfig.from_dict(read_toml(path), source=str(path))


