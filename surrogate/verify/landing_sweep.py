"""The landing sweep: the table and its law on another drive and behind other IMU settings.

Each level changes one thing of the simulator's configuration: the drive's
no-load speed or its rotor inertia (a factor of the nominal), the IMU's
pitch-rate noise or its latency (when the configuration has an IMU section).
The flight law keeps the motor line it was exported with: it knows its nominal
drive, and the sweep shows what another real drive does to it. The first
``landing_sweep_points`` points run at every level in the table arm (the
table's decisions and its law, through the same closed loop as the main run);
each level's tip-over rate is reported with its Wilson 95 % interval beside
the nominal one (the same points of the main run).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from surrogate.verify.frames import LANDING, _flag, _row_value, fraction
from surrogate.verify.landing import stat_ci

__all__ = ["SweepLevel", "landing_levels", "landing_sweep_rows"]

NO_IMU = ("the simulator's configuration has no IMU section: the landing sweep's IMU "
          "levels (pitch-rate noise, latency) were not run")
"""The note of a landing sweep whose simulator has no IMU to change."""


@dataclass(frozen=True)
class SweepLevel:
    """One level of the landing sweep: what it changes, and the configuration it runs."""

    kind: str
    label: str
    value: float
    unit: str
    config: object


def _drive(cfg, **changes):
    return dataclasses.replace(cfg, drive=dataclasses.replace(cfg.drive, **changes))


def _imu(cfg, **changes):
    return dataclasses.replace(cfg, imu=dataclasses.replace(cfg.imu, **changes))


def landing_levels(opts, cfg) -> tuple[list[SweepLevel], list[str]]:
    """The levels of the landing sweep of ``opts`` on the nominal ``cfg``, and the notes.

    Returns
    -------
    levels : list of SweepLevel
    notes : list of str
        Why levels were left out (a configuration without an IMU section).
    """
    d = cfg.drive
    levels = [SweepLevel("no_load_speed", f"no-load speed x {f:g} ({f * d.no_load_speed_rad_s:.4g}"
                         " rad/s)", float(f), "x nominal",
                         _drive(cfg, no_load_speed_rad_s=float(f) * d.no_load_speed_rad_s))
              for f in opts.landing_sweep_no_load_factors]
    levels += [SweepLevel("rotor_inertia", f"rotor inertia x {f:g} "
                          f"({f * d.rotor_inertia_kg_m2:.3g} kg m2)", float(f), "x nominal",
                          _drive(cfg, rotor_inertia_kg_m2=float(f) * d.rotor_inertia_kg_m2))
               for f in opts.landing_sweep_rotor_inertia_factors]
    notes = []
    imu_levels = (("pitch_rate_noise", "pitch_rate_noise_rad_s", "IMU pitch-rate noise",
                   "rad/s", 1.0, opts.landing_sweep_pitch_rate_noise_rad_s),
                  ("latency", "latency_s", "IMU latency", "ms", 1e3,
                   opts.landing_sweep_latency_s))
    if getattr(cfg, "imu", None) is None:
        if any(v for *_rest, v in imu_levels):
            notes.append(NO_IMU)
        return levels, notes
    for kind, field, name, unit, scale, values in imu_levels:
        levels += [SweepLevel(kind, f"{name} {scale * x:g} {unit}", float(x), unit,
                              _imu(cfg, **{field: float(x)})) for x in values]
    return levels, notes


def _row(level, rows, seed) -> dict:
    """The tip-over rate, landings on wheels and |landing pitch| of one level's rows."""
    tip = np.array([_flag(r, "tipped_over") for r in rows], bool)
    on = np.array([_flag(r, "lands_on_wheels") for r in rows], bool)
    pitch = np.array([_row_value(r, LANDING) for r in rows], float)
    return {"kind": level.kind, "label": level.label, "value": level.value,
            "unit": level.unit, "n": len(rows), "tipped_over": fraction(tip),
            "lands_on_wheels": fraction(on),
            "abs_landing_pitch_median_deg": stat_ci(np.abs(pitch[on]), seed, True)}


def landing_sweep_rows(trials, levels, nominal_rows, seed, run) -> list[dict]:
    """One row per level (the nominal first): the tip-over rate with its interval.

    Parameters
    ----------
    trials : list of dict
        The table arm's trials of the swept points.
    levels : list of SweepLevel
    nominal_rows : list of dict
        The main run's rows of the same points.
    seed : int
        Seed of the bootstrap.
    run : callable
        ``run(trials, config, name) -> rows``: simulates the trials with a configuration
        (``name``: a folder name for the level's runner files).
    """
    nominal = SweepLevel("nominal", "nominal drive and IMU", 1.0, "", None)
    out = [_row(nominal, nominal_rows, seed)]
    for i, lv in enumerate(levels):
        rows = run([dict(t) for t in trials], lv.config, f"landing_sweep_{i:02d}_{lv.kind}")
        out.append(_row(lv, rows, seed))
    return out
