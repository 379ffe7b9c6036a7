"""Closed loop: the table's lookup as the vehicle's controller, in Python or as compiled C.

- :mod:`~surrogate.closedloop.lookup`: the exported C's lookup in single precision;
- :mod:`~surrogate.closedloop.sil`: the C export built and called through ctypes;
- :mod:`~surrogate.closedloop.controller`: the anticipatory controller and the
  runner's trial function;
- :mod:`~surrogate.closedloop.scoring`: the table's scalarised objective;
- :mod:`~surrogate.closedloop.intervals`: Wilson and bootstrap intervals.
"""

from surrogate.closedloop.controller import ControllerSpec, TableController, controlled_row
from surrogate.closedloop.intervals import bootstrap_mean_interval, wilson_interval
from surrogate.closedloop.lookup import Decision, TableLookup
from surrogate.closedloop.scoring import Scorer
from surrogate.closedloop.sil import CLookup, CompilerMissing, build_library, find_compiler

__all__ = ["ControllerSpec", "TableController", "controlled_row", "bootstrap_mean_interval",
           "wilson_interval", "Decision", "TableLookup", "Scorer", "CLookup",
           "CompilerMissing", "build_library", "find_compiler"]
