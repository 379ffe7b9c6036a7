"""surrogate: from an obstacle-crossing simulator to an embedded lookup table.

The public namespace. The chain, stage by stage:

- simulator: :func:`simulate`, :func:`simulate_row`, :class:`SimConfig`;
- designs of experiments: :func:`paper_design`, :func:`full_factorial`,
  :func:`latin_hypercube`, :func:`sobol`, :func:`load_design`, :func:`run_campaign`;
- response surfaces: :class:`FitSet`, :class:`PolynomialSurface`;
- optimisation: :func:`optimise_table`, :class:`OptimiseConfig`, :class:`CrossingTable`;
- exporters: :func:`export_table`, :func:`lookup`, :func:`lookup_policy`;
- closed loop: :func:`verify_table`;
- the stages, one call each with a typed options object: :func:`run_doe`,
  :func:`fit_dataset`, :func:`optimise_fits`, :func:`write_exports`,
  :func:`verify_closed_loop`, :func:`write_report`;
- pipeline: :func:`load_study`, :func:`run_pipeline`;
- sensitivity and calibration: :func:`run_sensitivity`, :func:`load_sensitivity_study`,
  :func:`vehicle_config`, :func:`calibrate`, :func:`calibrate_statements`.

Names are imported on first use, so ``import surrogate`` stays light.
"""

from surrogate.errors import InputError, SimulationError, SurrogateError

__version__ = "0.1.0"

_LAZY = {
    # simulator
    "SimConfig": "surrogate.sim",
    "load_sim_config": "surrogate.sim",
    "simulate": "surrogate.sim",
    "simulate_row": "surrogate.sim",
    "validate_trial": "surrogate.sim",
    "CrossingResult": "surrogate.sim",
    "DATASET_COLUMNS": "surrogate.sim",
    # designs and campaigns
    "Design": "surrogate.doe",
    "Levels": "surrogate.doe",
    "Range": "surrogate.doe",
    "paper_design": "surrogate.doe",
    "full_factorial": "surrogate.doe",
    "latin_hypercube": "surrogate.doe",
    "sobol": "surrogate.doe",
    "points_design": "surrogate.doe",
    "load_design": "surrogate.doe",
    "run_campaign": "surrogate.doe",
    "read_dataset": "surrogate.doe",
    # response surfaces
    "FitSet": "surrogate.surfaces",
    "PolynomialSurface": "surrogate.surfaces",
    "poly_terms": "surrogate.surfaces",
    "compare_models": "surrogate.surfaces",
    "validate_heldout": "surrogate.surfaces",
    "DecisionSet": "surrogate.surfaces",
    "Calibration": "surrogate.surfaces",
    # optimisation and tables
    "OptimiseConfig": "surrogate.optimise",
    "load_optimise_config": "surrogate.optimise",
    "optimise_table": "surrogate.optimise",
    "CrossingTable": "surrogate.crossing_table",
    "read_table": "surrogate.crossing_table",
    "CellProblem": "surrogate.optimise",
    "torque_bounds": "surrogate.optimise",
    "epsilon_front": "surrogate.optimise",
    "knee_point": "surrogate.optimise",
    # exporters
    "export_table": "surrogate.export",
    "lookup": "surrogate.export",
    "lookup_policy": "surrogate.export",
    # closed loop
    "verify_table": "surrogate.verify",
    "calibrate_fits": "surrogate.verify",
    # stages
    "DoeOptions": "surrogate.stages",
    "run_doe": "surrogate.stages",
    "FitOptions": "surrogate.stages",
    "fit_dataset": "surrogate.stages",
    "validate_fits": "surrogate.stages",
    "optimise_fits": "surrogate.stages",
    "ExportOptions": "surrogate.stages",
    "write_exports": "surrogate.stages",
    "VerifyOptions": "surrogate.stages",
    "verify_closed_loop": "surrogate.stages",
    "RefineOptions": "surrogate.stages",
    "refine_rounds": "surrogate.stages",
    "write_report": "surrogate.stages",
    # pipeline
    "Study": "surrogate.pipeline",
    "load_study": "surrogate.pipeline",
    "run_pipeline": "surrogate.pipeline",
    "check_trends": "surrogate.pipeline",
    # sensitivity and calibration over the unpublished parameters
    "PARAMETERS": "surrogate.sensitivity",
    "Parameter": "surrogate.sensitivity",
    "vehicle_config": "surrogate.sensitivity",
    "SensitivityStudy": "surrogate.sensitivity",
    "SensitivityResult": "surrogate.sensitivity",
    "load_sensitivity_study": "surrogate.sensitivity",
    "run_sensitivity": "surrogate.sensitivity",
    "trend_robustness": "surrogate.sensitivity",
    "calibrate": "surrogate.sensitivity",
    "CalibrationResult": "surrogate.sensitivity",
    "read_reference": "surrogate.sensitivity",
    "calibrate_statements": "surrogate.sensitivity",
    "StatementsResult": "surrogate.sensitivity",
}

__all__ = ["__version__", "InputError", "SimulationError", "SurrogateError", *_LAZY]


def __getattr__(name):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'surrogate' has no attribute {name!r}")


def __dir__():
    return sorted(__all__)
