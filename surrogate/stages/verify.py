"""The verify stage: the table in closed loop in the simulator, against the baseline."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from surrogate._typedconfig import ConfigMapping, check_fields, spec
from surrogate.errors import InputError

__all__ = ["VerifyOptions", "verify_closed_loop", "verify_paths"]


@dataclass(frozen=True)
class VerifyOptions(ConfigMapping):
    """Options of :func:`verify_closed_loop`."""

    points: int = spec(20, doc="Number of (vc, hO) points off the DoE grid (at least 1).")
    seed: int = spec(0, doc="Seed of the points.", range=(0, None))

    def __post_init__(self):
        check_fields(self)


def verify_paths(out) -> tuple[Path, Path]:
    """The per-point CSV and the summary JSON that :func:`verify_closed_loop` writes.

    Examples
    --------
    >>> [p.as_posix() for p in verify_paths("run/verify.csv")]
    ['run/verify.csv', 'run/verify.summary.json']
    """
    path = Path(out)
    return path, path.with_suffix(".summary.json")


def verify_closed_loop(table, options: VerifyOptions | None = None, *, fits=None,
                       sim_config=None, out=None, simulate=None):
    """Simulate seeded points with the table's settings and with the baseline.

    Parameters
    ----------
    table : CrossingTable, str or Path
        The table, or its CSV written by :func:`optimise_fits`.
    options : VerifyOptions, optional
        Number of points and their seed.
    fits : FitSet, PolynomialFits, str or Path, optional
        Surrogates whose predictions are compared with the simulation (default:
        the table's predicted columns, interpolated).
    sim_config : SimConfig, str or Path, optional
        Simulator config or its TOML file (default: the built-in defaults).
    out : str or Path, optional
        Write the per-point results and the summary there (:func:`verify_paths`).
    simulate : callable, optional
        ``simulate(trial, config) -> row`` in place of the bundled simulator.

    Returns
    -------
    VerifyReport
    """
    opts = options or VerifyOptions()
    if opts.points < 1:
        raise InputError(f"--points must be at least 1, got {opts.points}")
    from surrogate.optimise import load_fits, read_table
    from surrogate.sim.config import load_sim_config
    from surrogate.verify import verify_table

    if isinstance(table, (str, Path)):
        table = read_table(table)
    if isinstance(fits, (str, Path)):
        fits = load_fits(fits)
    if sim_config is None or isinstance(sim_config, (str, Path)):
        sim_config = load_sim_config(sim_config)
    if out is not None and not Path(out).parent.exists():
        raise InputError(f"--out directory {str(Path(out).parent)!r} does not exist")
    report = verify_table(table, opts.points, opts.seed, sim_config, fits, simulate=simulate)
    if out is not None:
        from surrogate.optimise.fits import _atomic_write_text

        points, summary = verify_paths(out)
        _atomic_write_text(points, report.points.to_csv(index=False, float_format="%.10g"))
        _atomic_write_text(summary, json.dumps(report.summary, indent=1))
    return report
