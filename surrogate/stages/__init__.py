"""The stages of the chain, one library call each: doe -> fit -> optimise -> export ->
verify -> report.

Each stage function takes the previous stage's object (or the file it was
written to), a typed options object and the locations of its outputs, writes
them and returns its own object:

- doe: :func:`run_doe` with :class:`DoeOptions` -> ``CampaignResult``;
- fit and held-out validation: :func:`fit_dataset` with :class:`FitOptions` -> ``FitSet``;
- optimise: :func:`optimise_fits` with ``OptimiseConfig`` -> ``CrossingTable``;
- export: :func:`write_exports` with :class:`ExportOptions` -> the files written;
- verify: :func:`verify_closed_loop` with :class:`VerifyOptions` -> ``VerifyReport``;
- refine: :func:`refine_rounds` with :class:`RefineOptions` -> the rows of rounds.csv;
- report: :func:`write_report` with the study -> ``report.html``.

The command line (``surrogate doe``, ``fit``, ...) and the pipeline
(``surrogate run``) both call these functions. pandas, scikit-learn, cvxpy and
matplotlib are imported only when a stage that needs them runs.
"""

from surrogate.stages.doe import DoeOptions, doe_command, plan_doe, run_doe
from surrogate.stages.export import ExportOptions, write_exports
from surrogate.stages.fit import FitOptions, fit_dataset, validate_fits, validation_path
from surrogate.stages.optimise import optimise_fits, table_paths
from surrogate.stages.refine import RefineOptions, refine_rounds
from surrogate.stages.report import write_report
from surrogate.stages.verify import VerifyOptions, verify_closed_loop, verify_paths

__all__ = [
    "DoeOptions", "run_doe", "plan_doe", "doe_command",
    "FitOptions", "fit_dataset", "validate_fits", "validation_path",
    "optimise_fits", "table_paths",
    "ExportOptions", "write_exports",
    "VerifyOptions", "verify_closed_loop", "verify_paths",
    "RefineOptions", "refine_rounds",
    "write_report",
]
