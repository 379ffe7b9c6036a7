"""The vehicle's controller: the drive's speed loop, the table lookup, the anticipatory decision.

- ``surrogate.control.speed``: the drive's PI on wheel-rim speed, or a constant
  torque while climbing;
- ``surrogate.control.lookup``: the table lookup, in single precision as the
  exported C computes it (its rule in the module's docstring);
- ``surrogate.control.vehicle``: the protocol the simulator calls, the open-loop
  trial and the anticipatory controller;
- ``surrogate.control.flight``: the flight law from take-off to touchdown, in
  single precision as the exported C computes it, and
  ``surrogate.control.flight_meta``: the law a table carries.
"""

from surrogate.control.flight import FlightLaw, FlightLawParams
from surrogate.control.flight_meta import flight_law_of
from surrogate.control.lookup import (
    POLICY_CONSTANT,
    POLICY_HOLD,
    Decision,
    TableLookup,
    table_fallbacks,
)
from surrogate.control.speed import SpeedController
from surrogate.control.vehicle import (
    DAMPER_TIME_CONSTANT_S,
    DETECTION_DISTANCE_M,
    BaselineLookup,
    ControllerSpec,
    OpenLoopController,
    TableController,
    VehicleController,
)

__all__ = ["POLICY_CONSTANT", "POLICY_HOLD", "Decision", "TableLookup", "table_fallbacks",
           "SpeedController", "DAMPER_TIME_CONSTANT_S", "DETECTION_DISTANCE_M", "BaselineLookup",
           "ControllerSpec", "OpenLoopController", "TableController", "VehicleController",
           "FlightLaw", "FlightLawParams", "flight_law_of"]
