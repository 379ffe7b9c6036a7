"""The verification's options, declared once: the stage's options, the study's [verify], the CLI.

:class:`VerifyOptions` is what :func:`~surrogate.verify.verify_table` and
:func:`surrogate.stages.verify_closed_loop` take, the ``[verify]`` section of a
study file and the source of ``surrogate verify``'s defaults. :class:`LoopSettings`
is one closed loop of the run (the main one, or one level of the sweep).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from surrogate._typedconfig import ConfigMapping, check_fields, spec
from surrogate.control import DAMPER_TIME_CONSTANT_S, DETECTION_DISTANCE_M
from surrogate.errors import InputError

__all__ = ["VerifyOptions", "LoopSettings"]


@dataclass(frozen=True)
class VerifyOptions(ConfigMapping):
    """Options of the closed-loop verification.

    Examples
    --------
    >>> opts = VerifyOptions(points=20, sil=True)
    >>> opts.loop()
    LoopSettings(detection_distance_m=1.0, damper_time_constant_s=0.01, sigma_ho_m=0.0, \
sigma_vc_m_s=0.0)
    >>> [round(lv.damper_time_constant_s, 3) for lv in opts.sweep_levels()]
    [0.01, 0.01, 0.01, 0.03, 0.1]
    """

    points: int = spec(200, doc="Number of (vc, hO) points off the DoE grid (at least 1; 0 in "
                       "a study skips the verify stage).", range=(0, None))
    seed: int = spec(0, doc="Seed of the points and of the measurement noise.", range=(0, None))
    sil: bool = spec(False, doc="Look up with the exported C, compiled and called through "
                     "ctypes (software in the loop); without a C compiler, the Python lookup.")
    detection_distance_m: float = spec(DETECTION_DISTANCE_M, doc="Distance ahead at which the "
                                       "obstacle is detected (m).", range=(0.001, 100.0))
    damper_time_constant_s: float = spec(DAMPER_TIME_CONSTANT_S, doc="Time constant of the "
                                         "damper's first-order lag (s).", range=(0.0, 10.0))
    sigma_ho_m: float = spec(0.0, doc="Standard deviation of the measured hO (m).",
                             range=(0.0, 1.0))
    sigma_vc_m_s: float = spec(0.0, doc="Standard deviation of the measured vc (m/s).",
                               range=(0.0, 10.0))
    sweep_points: int = spec(0, doc="Points (the first of the points) repeated at the sweep's "
                             "noise levels and lags (0: no sweep).", range=(0, 10000))
    sweep_sigma_ho_m: tuple[float, ...] = spec((0.002, 0.005), doc="Noise levels of the sweep: "
                                               "sigma of hO (m), paired with sweep_sigma_vc_m_s.",
                                               range=(0.0, 1.0))
    sweep_sigma_vc_m_s: tuple[float, ...] = spec((0.2, 0.5), doc="Noise levels of the sweep: "
                                                 "sigma of vc (m/s).", range=(0.0, 10.0))
    sweep_lag_s: tuple[float, ...] = spec((0.03, 0.1), doc="Damper lags of the sweep (s).",
                                          range=(0.0, 10.0))
    mdf_points: int = spec(0, doc="Points (the first of the points) whose closed-loop time "
                           "series, with the table and with the baseline, are written as MDF4 "
                           "files in mdf/ beside the per-point results (0: none; needs "
                           "asammdf).", range=(0, 10000))
    law_arm: bool = spec(True, doc="With a table that carries a flight law, also run the "
                         "baseline's decisions with the law (the law arm: what the law alone "
                         "does).")
    landing_sweep_points: int = spec(0, doc="Points (the first of the points) repeated with the "
                                     "table and its law at every level of the landing sweep: "
                                     "another drive and other IMU settings (0: no sweep).",
                                     range=(0, 10000))
    landing_sweep_no_load_factors: tuple[float, ...] = spec(
        (0.8, 1.2), doc="Landing sweep: factors of the drive's no-load speed (the law keeps "
        "the motor line it was exported with).", range=(0.05, 20.0))
    landing_sweep_rotor_inertia_factors: tuple[float, ...] = spec(
        (0.0, 4.0), doc="Landing sweep: factors of the motor's rotor inertia.",
        range=(0.0, 100.0))
    landing_sweep_pitch_rate_noise_rad_s: tuple[float, ...] = spec(
        (0.05, 0.2), doc="Landing sweep: standard deviations of the IMU's pitch-rate noise "
        "(rad/s).", range=(0.0, 100.0))
    landing_sweep_latency_s: tuple[float, ...] = spec(
        (0.002, 0.005), doc="Landing sweep: latencies of the IMU (s).", range=(0.0, 1.0))

    def __post_init__(self):
        check_fields(self)

    def loop(self) -> LoopSettings:
        """The main closed loop."""
        return LoopSettings(self.detection_distance_m, self.damper_time_constant_s,
                            self.sigma_ho_m, self.sigma_vc_m_s)

    def sweep_levels(self) -> list[LoopSettings]:
        """The main loop, then each noise level of the sweep, then each damper lag."""
        if len(self.sweep_sigma_ho_m) != len(self.sweep_sigma_vc_m_s):
            raise InputError("sweep_sigma_ho_m and sweep_sigma_vc_m_s need the same number of "
                             f"levels, got {len(self.sweep_sigma_ho_m)} and "
                             f"{len(self.sweep_sigma_vc_m_s)}")
        loop = self.loop()
        levels = [loop]
        for sh, sv in zip(self.sweep_sigma_ho_m, self.sweep_sigma_vc_m_s, strict=True):
            levels.append(LoopSettings(loop.detection_distance_m, loop.damper_time_constant_s,
                                       float(sh), float(sv)))
        for lag in self.sweep_lag_s:
            levels.append(LoopSettings(loop.detection_distance_m, float(lag), loop.sigma_ho_m,
                                       loop.sigma_vc_m_s))
        for lv in levels:
            lv.check()
        return levels


@dataclass(frozen=True)
class LoopSettings:
    """One closed loop: detection distance, damper lag and measurement noise."""

    detection_distance_m: float = DETECTION_DISTANCE_M
    damper_time_constant_s: float = DAMPER_TIME_CONSTANT_S
    sigma_ho_m: float = 0.0
    sigma_vc_m_s: float = 0.0

    def check(self) -> None:
        """Every setting finite and at least its lower bound."""
        for name, lo in (("detection_distance_m", 1e-3), ("damper_time_constant_s", 0.0),
                         ("sigma_ho_m", 0.0), ("sigma_vc_m_s", 0.0)):
            x = getattr(self, name)
            if not (isinstance(x, (int, float)) and math.isfinite(x) and x >= lo):
                raise InputError(f"--{name.replace('_', '-')} must be a finite number >= {lo:g}, "
                                 f"got {x!r}")
