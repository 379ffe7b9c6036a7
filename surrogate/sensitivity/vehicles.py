"""Run a list of sampled vehicles, each as a reduced DoE campaign.

Every vehicle is one :func:`~surrogate.doe.run_campaign` of the study's
reduced design under that vehicle's config, with its dataset in
``vehicles/`` and every trial in one shared trial store: a killed study
resumes where it stopped, ``--jobs`` and ``--scheduler`` work as for any
campaign, and vehicles met twice (or trials shared between studies with the
same store) are simulated once.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from surrogate.doe import read_dataset, run_campaign
from surrogate.sensitivity.outputs import vehicle_outputs
from surrogate.sensitivity.parameters import vehicle_config

__all__ = ["VehicleRuns", "run_vehicles"]

log = logging.getLogger(__name__)


@dataclass
class VehicleRuns:
    """Outputs of a batch of vehicles and what running them cost."""

    outputs: pd.DataFrame
    n_trials: int = 0
    n_simulated: int = 0
    n_reused: int = 0
    datasets: list = field(default_factory=list)


def run_vehicles(study, stage: str, names, X, *, jobs=None, scheduler=None,
                 progress: bool | None = None, command: str | None = None) -> VehicleRuns:
    """Run the vehicles ``X`` (one row of parameter values per vehicle).

    Parameters
    ----------
    study : SensitivityStudy
    stage : str
        Dataset name prefix (``morris``, ``sobol``, ``default``).
    names : sequence of str
        The parameters, the columns of ``X``.
    X : array (n, len(names))
    jobs, scheduler : optional
        As for :func:`~surrogate.doe.run_campaign`.

    Returns
    -------
    VehicleRuns
        ``outputs`` has one row per vehicle (see :func:`vehicle_outputs`).
    """
    from tqdm.auto import tqdm

    X = np.asarray(X, dtype=float).reshape(-1, len(names))
    base = study.base_config()
    store = study.run_dir / "trials.sqlite"
    folder = study.run_dir / "vehicles"
    runs = VehicleRuns(outputs=pd.DataFrame())
    rows = []
    bar = tqdm(total=len(X), desc=f"{study.study.name} {stage}", unit="vehicle",
               disable=None if progress is None else not progress, leave=False)
    with bar:
        for i, x in enumerate(X):
            config = vehicle_config(dict(zip(names, map(float, x), strict=True)), base)
            name = f"{stage}-{i:04d}" if len(X) > 1 or stage != "default" else stage
            out = Path(folder) / f"{name}.csv"
            res = run_campaign(study.design(config, name), out, jobs=jobs, scheduler=scheduler,
                               store=store, trial_function=study.study.trial_function,
                               progress=False, command=command)
            runs.n_trials += res.n_trials
            runs.n_simulated += res.n_simulated
            runs.n_reused += res.n_reused
            runs.datasets.append(out)
            rows.append(vehicle_outputs(read_dataset(out)))
            bar.update()
    log.info("%s: %d vehicles, %d trials (%d simulated, %d from the store)", stage, len(X),
             runs.n_trials, runs.n_simulated, runs.n_reused)
    runs.outputs = pd.DataFrame(rows)
    return runs
