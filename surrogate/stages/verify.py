"""The verify stage: the table in closed loop in the simulator, against the baseline.

Its options are :class:`surrogate.verify.VerifyOptions`, the study file's ``[verify]``.
"""

from __future__ import annotations

import json
from pathlib import Path

from surrogate.errors import InputError
from surrogate.verify import VerifyOptions

__all__ = ["VerifyOptions", "verify_closed_loop", "verify_paths", "sweep_path"]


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
                       sim_config=None, out=None, simulate=None, jobs=None, scheduler=None,
                       store=None, progress=None, retry_failed=False):
    """Simulate seeded points with the table's settings and with the baseline.

    Parameters
    ----------
    table : CrossingTable, str or Path
        The table, or its CSV written by :func:`optimise_fits`.
    options : VerifyOptions, optional
        Points, seed, closed loop (detection, lag, noise), software in the loop, sweep.
    fits : FitSet, PolynomialFits, str or Path, optional
        Surrogates whose predictions are compared with the simulation (default:
        the table's predicted columns, interpolated).
    sim_config : SimConfig, str or Path, optional
        Simulator config or its TOML file (default: the built-in defaults).
    out : str or Path, optional
        Write the per-point results and the summary there (:func:`verify_paths`), and
        with ``options.mdf_points`` the first points' MDF4 files in ``mdf/`` beside them
        (``surrogate.verify.mdf.write_point_mdfs``).
    simulate : callable, optional
        ``simulate(trial, config) -> row`` in place of the bundled simulator (run in
        this process, decisions from the true speed).
    jobs, scheduler, store : optional
        The DoE runner's worker processes, Dask scheduler and trial store
        (default store: ``<out stem>.trials.sqlite`` beside ``out``, else none kept).
    progress : bool, optional
        Progress bar of the runner.
    retry_failed : bool
        Run again the stored trials that failed (those whose C lookup could not
        be built are run again in any case).

    Returns
    -------
    VerifyReport
    """
    from surrogate._paths import refuse_overwrite
    from surrogate.checks import check_seed

    opts = options or VerifyOptions()
    if opts.points < 1:
        raise InputError(f"--points must be at least 1, got {opts.points}")
    if opts.mdf_points > 0:
        _check_mdf(out)
    check_seed(opts.seed, "--seed")
    if out is not None:
        if Path(out).suffix.lower() != ".csv":
            raise InputError(f"--out must name a .csv file, got {str(out)!r}")
        tpath = table if isinstance(table, (str, Path)) else None
        refuse_overwrite(
            dict(zip(("--out", "--out summary"), verify_paths(out), strict=True)),
            {"TABLE": tpath, "table metadata": tpath and Path(tpath).with_suffix(".meta.json"),
             "--fits": fits if isinstance(fits, (str, Path)) else None,
             "--sim-config": sim_config if isinstance(sim_config, (str, Path)) else None})
    from surrogate.crossing_table import read_table
    from surrogate.optimise import load_fits
    from surrogate.sim.config import load_sim_config
    from surrogate.verify import verify_table

    table_path = None
    if isinstance(table, (str, Path)):
        table_path = Path(table).resolve()
        table = read_table(table)
    if isinstance(fits, (str, Path)):
        fits = load_fits(fits)
    if sim_config is None or isinstance(sim_config, (str, Path)):
        sim_config = load_sim_config(sim_config)
    if out is not None and not Path(out).parent.exists():
        raise InputError(f"--out directory {str(Path(out).parent)!r} does not exist")
    work_dir = None
    if out is not None:
        work_dir = Path(out).parent / f"{Path(out).stem}_trials"
        if store is None:
            store = work_dir / "trials.sqlite"
    report = verify_table(table, opts, fits=fits, sim_config=sim_config, simulate=simulate,
                          table_path=table_path, jobs=jobs, scheduler=scheduler, store=store,
                          work_dir=work_dir, progress=progress, retry_failed=retry_failed)
    if out is not None:
        from surrogate._atomic import write_set

        points, summary = verify_paths(out)
        write_set({points: report.points.to_csv(index=False, float_format="%.10g"),
                   summary: json.dumps(report.summary, indent=1, default=_plain)})
        if len(report.sweep) > 1:
            from surrogate.verify import sweep_figure

            sweep_figure(report.sweep, sweep_path(out))
        if opts.mdf_points > 0:
            from surrogate.verify.core import _cav_max
            from surrogate.verify.mdf import mdf_dir, write_point_mdfs

            write_point_mdfs(table, sim_config, report.points, opts.mdf_points, opts.loop(),
                             _cav_max(table), mdf_dir(out))
    return report


def _check_mdf(out) -> None:
    """MDF4 files need ``out`` (they go in ``mdf/`` beside it) and asammdf."""
    if out is None:
        raise InputError("--mdf-points needs --out: the MDF4 files are written in mdf/ beside "
                         "the per-point results; pass --out REPORT.csv or --mdf-points 0")
    from surrogate.sim.mdf import require_asammdf
    from surrogate.verify.mdf import mdf_dir

    require_asammdf("--mdf-points")
    where = mdf_dir(out)
    if where.exists() and not where.is_dir():
        raise InputError(f"--mdf-points: {str(where)!r} is a file, where the MDF4 files' "
                         "directory goes; move it or choose another --out")


def sweep_path(out) -> Path:
    """The figure of the improvement against noise level and damper lag beside ``out``.

    Examples
    --------
    >>> sweep_path("run/verify.csv").as_posix()
    'run/verify_sweep.png'
    """
    path = Path(out)
    return path.with_name(f"{path.stem}_sweep.png")


def _plain(x):
    if hasattr(x, "item"):
        return x.item()
    raise TypeError(f"{type(x).__name__} is not JSON serialisable")
