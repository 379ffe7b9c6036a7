"""Morris screening and Sobol' indices, computed by SALib.

Thin wrappers that fix the problem layout, the seeds and the handling of
missing outputs: a Morris trajectory or a Sobol' base sample with a NaN
output is left out of that output's indices (and counted), instead of
poisoning every index.

Examples
--------
>>> import numpy as np
>>> from SALib.test_functions import Ishigami
>>> problem = problem_of(["x1", "x2", "x3"], [(-np.pi, np.pi)] * 3)
>>> X = sobol_sample(problem, 256, seed=1)
>>> r = sobol_indices(problem, Ishigami.evaluate(X), seed=1)
>>> [round(float(s), 1) for s in r["S1"]]
[0.3, 0.4, 0.0]
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence

import numpy as np

__all__ = ["problem_of", "morris_sample", "morris_indices", "sobol_sample", "sobol_indices"]


def problem_of(names: Sequence[str], bounds: Sequence[tuple[float, float]]) -> dict:
    """SALib's problem dictionary."""
    return {"num_vars": len(names), "names": list(names),
            "bounds": [[float(lo), float(hi)] for lo, hi in bounds]}


def morris_sample(problem: dict, trajectories: int, *, levels: int = 4, seed: int = 0):
    """Morris one-at-a-time trajectories: ``trajectories * (D + 1)`` points, one per row."""
    from SALib.sample import morris

    return morris.sample(problem, trajectories, num_levels=levels, seed=seed)


def morris_indices(problem: dict, X, Y, *, levels: int = 4, seed: int = 0,
                   resamples: int = 1000) -> dict:
    """μ*, μ, σ and the 95 % bootstrap interval of μ* for one output.

    Trajectories with a non-finite output are dropped; ``n_trajectories`` in
    the result counts those used (all indices are NaN if none is left).
    """
    from SALib.analyze import morris

    D = problem["num_vars"]
    X = np.asarray(X, dtype=float)
    Y = np.asarray(Y, dtype=float).ravel()
    keep = np.isfinite(Y.reshape(-1, D + 1)).all(axis=1)
    n = int(keep.sum())
    if n == 0:
        nan = np.full(D, np.nan)
        return {"mu_star": nan, "mu": nan, "sigma": nan, "mu_star_conf": nan,
                "n_trajectories": 0}
    rows = np.repeat(keep, D + 1)
    r = morris.analyze(problem, X[rows], Y[rows], num_levels=levels, num_resamples=resamples,
                       conf_level=0.95, seed=seed, print_to_console=False)
    return {"mu_star": np.asarray(r["mu_star"], dtype=float),
            "mu": np.asarray(r["mu"], dtype=float),
            "sigma": np.asarray(r["sigma"], dtype=float),
            "mu_star_conf": np.asarray(r["mu_star_conf"], dtype=float),
            "n_trajectories": n}


def sobol_sample(problem: dict, base_samples: int, *, seed: int = 0):
    """Saltelli's scheme on a scrambled Sobol' sequence: ``base_samples * (D + 2)`` points.

    ``base_samples`` should be a power of two (the sequence's balance).
    """
    from SALib.sample import sobol

    return sobol.sample(problem, base_samples, calc_second_order=False, scramble=True,
                        seed=seed)


def sobol_indices(problem: dict, Y, *, seed: int = 0, resamples: int = 1000) -> dict:
    """First-order and total Sobol' indices with 95 % bootstrap half-widths.

    Base samples whose block of ``D + 2`` outputs has a non-finite value are
    dropped; ``n_base`` counts those used.
    """
    from SALib.analyze import sobol

    D = problem["num_vars"]
    Y = np.asarray(Y, dtype=float).ravel()
    blocks = Y.reshape(-1, D + 2)
    keep = np.isfinite(blocks).all(axis=1)
    n = int(keep.sum())
    if n < 2 or np.ptp(blocks[keep]) == 0:
        nan = np.full(D, np.nan)
        return {"S1": nan, "S1_conf": nan, "ST": nan, "ST_conf": nan, "n_base": n}
    with warnings.catch_warnings():  # a share of trials crossed is often constant in parts
        warnings.filterwarnings("ignore", "Constant values encountered", UserWarning)
        r = sobol.analyze(problem, blocks[keep].ravel(), calc_second_order=False,
                          num_resamples=resamples, conf_level=0.95, seed=seed,
                          print_to_console=False)
    return {"S1": np.asarray(r["S1"], dtype=float), "S1_conf": np.asarray(r["S1_conf"]),
            "ST": np.asarray(r["ST"], dtype=float), "ST_conf": np.asarray(r["ST_conf"]),
            "n_base": n}
