"""Closed-loop verification of a crossing table in the simulator (its names load on first use).

- :func:`verify_table` with :class:`VerifyOptions` -> :class:`VerifyReport`: seeded
  points off the DoE grid, in closed loop with the table and with the baseline;
- ``surrogate.verify.trials``: the runner's trial function
  (``TRIAL_FUNCTION``) that rebuilds the vehicle's controller in any process;
- ``surrogate.verify.sil``: the exported C built and called through ctypes
  (software in the loop), in the user's private build cache
  (``surrogate.verify.sil_cache``);
- ``surrogate.verify.scoring``: the table's scalarised objective;
- ``surrogate.verify.intervals``: Wilson and bootstrap intervals;
- ``surrogate.verify.plots``: the figure of the sweep.

The controller itself (lookup, anticipatory decision, speed loop) is
``surrogate.control``.
"""

from surrogate.verify.options import LoopSettings, VerifyOptions

_LAZY = {
    "verify_table": "core",
    "NO_COMPILER": "core",
    "ControlledDesign": "design",
    "TIE_TOLERANCE": "frames",
    "bootstrap_mean_interval": "intervals",
    "wilson_interval": "intervals",
    "sweep_figure": "plots",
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
