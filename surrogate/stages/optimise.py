"""The optimise stage: the optimal c_AV and τ table over vc x hO from fitted surrogates."""

from __future__ import annotations

from pathlib import Path

from surrogate.errors import InputError

__all__ = ["optimise_fits", "table_paths", "check_out"]


def table_paths(out) -> tuple[Path, Path]:
    """The table CSV and its provenance sidecar that :func:`optimise_fits` writes.

    Examples
    --------
    >>> [p.as_posix() for p in table_paths("run/table.csv")]
    ['run/table.csv', 'run/table.meta.json']
    """
    path = Path(out)
    return path, path.with_suffix(".meta.json")


def check_out(out) -> None:
    """Refuse a table path that is not a .csv file in an existing directory."""
    path = Path(out)
    if path.suffix.lower() != ".csv":
        raise InputError(f"--out must name a .csv file, got {str(out)!r}")
    if not path.parent.exists():
        raise InputError(f"--out directory {str(path.parent)!r} does not exist; create it first")


def optimise_fits(fits, config=None, *, out=None, figures=None, flight=None):
    """Optimise c_AV and τ at every vc x hO breakpoint; write the table.

    Parameters
    ----------
    fits : FitSet, PolynomialFits, str or Path
        The surrogates, or their FITS.json.
    config : OptimiseConfig, optional
        The optimiser's typed config: grid, method, damper, constraint,
        smoothing, solver (default: :class:`~surrogate.OptimiseConfig`).
    out : str or Path, optional
        Write the table there as CSV, with its provenance beside it
        (:func:`table_paths`); checked before anything is optimised.
    figures : str or Path, optional
        Also write heatmaps and Pareto fronts of some cells into this directory.
    flight : dict, optional
        The flight law the vehicle runs after the climb (``{"params": ..., "motor":
        ...}``, ``surrogate.stages.flight``): carried in the table's metadata, so
        that its exports and the closed-loop check run it.

    Returns
    -------
    CrossingTable

    Examples
    --------
    >>> from surrogate import optimise_fits
    >>> from surrogate.optimise import OptimiseConfig, demo_fits
    >>> from surrogate.optimise.config import GridConfig
    >>> cfg = OptimiseConfig(grid=GridConfig(vc_m_s=(3.0, 15.0), ho_pct_wr=(25.0, 100.0)))
    >>> optimise_fits(demo_fits(), cfg).grid("cav_ns_mm").shape
    (2, 2)
    """
    from surrogate._paths import check_creatable_dir, check_name_length, refuse_overwrite
    from surrogate.optimise import OptimiseConfig, load_fits, optimise_table

    if out is not None:
        check_out(out)
        refuse_overwrite(dict(zip(("--out", "--out metadata"), table_paths(out), strict=True)),
                         {"FITS.json": fits if isinstance(fits, (str, Path)) else None})
        check_name_length(table_paths(out)[1], "--out")
    if figures is not None:
        check_creatable_dir(figures, "--figures")
    cfg = config or OptimiseConfig()
    surrogates = load_fits(fits) if isinstance(fits, (str, Path)) else fits
    table = optimise_table(surrogates, cfg)
    if flight is not None:
        table.meta["flight"] = flight
    if figures is not None:
        from surrogate.optimise.plots import write_figures

        write_figures(table, surrogates, cfg, figures)
    if out is not None:
        table.to_csv(out)
    return table
