"""Closed-loop verification of a crossing table in the simulator (its names load on first use).

- :func:`verify_table` with :class:`VerifyOptions` -> :class:`VerifyReport`: seeded
  points off the DoE grid, in closed loop with the table and with the baseline;
- ``surrogate.verify.trials``: the runner's trial function
  (``TRIAL_FUNCTION``) that rebuilds the vehicle's controller in any process;
- ``surrogate.verify.sil``: the exported C built and called through ctypes
  (software in the loop), in the user's private build cache
  (``surrogate.verify.sil_cache``);
- ``surrogate.verify.landing``: the landing verdict of a table with a flight law
  (three arms: the table and its law, the baseline, the baseline's decisions and the
  law), its checks and the tip-over map; ``surrogate.verify.landing_sweep``: the
  landing on another drive and behind other IMU settings;
  ``surrogate.verify.traces``: pitch against time of a few points, simulated again;
  ``surrogate.verify.mdf``: the first points' time series as MDF4 files;
- ``surrogate.verify.scoring``: the table's scalarised objective;
- ``surrogate.verify.intervals``: Wilson and bootstrap intervals;
- ``surrogate.verify.plots``: the figures of the sweep, the tip-over maps, pitch
  against time and the landing sweep.

The controller itself (lookup, anticipatory decision, speed loop) is
``surrogate.control``.
"""

from surrogate.verify.options import LoopSettings, VerifyOptions

_LAZY = {
    "verify_table": "core",
    "calibrate_fits": "calibration",
    "interval_coverage": "coverage",
    "NO_COMPILER": "core",
    "ControlledDesign": "design",
    "TIE_TOLERANCE": "frames",
    "bootstrap_mean_interval": "intervals",
    "bootstrap_median_interval": "intervals",
    "landing_summary": "landing",
    "landing_checks": "landing",
    "fallback_fraction": "landing",
    "tipover_map": "landing",
    "pitch_traces": "traces",
    "write_point_mdfs": "mdf",
    "wilson_interval": "intervals",
    "sweep_figure": "plots",
    "tipover_maps": "plots",
    "pitch_time_figure": "plots",
    "landing_sweep_figure": "plots",
    "DOE_HO_PCT_WR": "points",
    "DOE_VC_M_S": "points",
    "verify_points": "points",
    "VerifyReport": "report",
    "Scorer": "scoring",
    "CLookup": "sil",
    "CFlightLaw": "sil",
    "load_flight_law": "sil",
    "CompilerMissing": "sil",
    "SilBuildError": "sil",
    "build_library": "sil",
    "find_compiler": "sil",
    "load_lookup": "sil",
    "TRIAL_FUNCTION": "trials",
    "controlled_row": "trials",
    "make_lookup": "trials",
}

__all__ = ["VerifyOptions", "LoopSettings", *_LAZY]


def __getattr__(name):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(f"surrogate.verify.{_LAZY[name]}"), name)
    raise AttributeError(f"module 'surrogate.verify' has no attribute {name!r}")
