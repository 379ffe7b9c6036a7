"""The fit stage: response surfaces per obstacle height, and their held-out validation."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from surrogate._typedconfig import ConfigMapping, check_fields, spec

__all__ = ["FitOptions", "FITTED_METRICS", "fit_dataset", "validate_fits", "validation_path"]

#: The metrics a fit models, each at every obstacle height.
FITTED_METRICS = ("delta_ec_j", "pitch_rate_t2_rad_s", "cdwo_s", "dxw_max_m")


@dataclass(frozen=True)
class FitOptions(ConfigMapping):
    """Options of :func:`fit_dataset` (those of :meth:`surrogate.FitSet.fit_dataset`).

    ``models`` may be given as a mapping ``{metric: model}``; it is kept as
    sorted ``(metric, model)`` pairs.
    """

    seed: int = spec(0, doc="Seed of the cross-validation folds (and of the GP).",
                     range=(0, None))
    cv_folds: int = spec(5, doc="Folds of the k-fold cross-validation.", range=(2, None))
    models: tuple[tuple[str, str], ...] = spec(
        (), doc="(metric, model) pairs overriding the default models; model 'cv' picks the "
                "best cross-validated candidate.")
    nonnegative: tuple[str, ...] = spec(
        (), doc="Metrics whose prediction is constrained to be >= 0 over the design box.",
        choices=FITTED_METRICS)
    robust: str = spec("off", doc="Robust fitting.", choices=("off", "bisquare"))
    normalize: bool = spec(True, doc="Solve in centred and scaled variables.")
    select: bool = spec(True, doc="Score the candidate models (poly11..poly33) of every "
                                  "metric and height.")
    gp: bool = spec(False, doc="Also score a Gaussian process in the model selection.")
    decision: bool = spec(False, doc="Also fit the decision models (pooled polynomial, forest "
                                     "and regime candidates chosen by CV, CV+ intervals).")

    def __post_init__(self):
        models = dict(self.models.items() if isinstance(self.models, Mapping) else self.models)
        object.__setattr__(self, "models", tuple(sorted(models.items())))
        object.__setattr__(self, "nonnegative", tuple(dict.fromkeys(self.nonnegative)))
        check_fields(self)


def _frame(data):
    if isinstance(data, (str, Path)):
        from surrogate.doe import read_dataset

        return read_dataset(data)
    return data


def _path(x):
    return x if isinstance(x, (str, Path)) else None


def _fitset(fits):
    if isinstance(fits, (str, Path)):
        from surrogate.surfaces.fitset import FitSet

        return FitSet.from_json(fits)
    return fits


def validation_path(fits_path) -> Path:
    """``FITS.json`` -> ``FITS.validation.csv`` in the same directory.

    Examples
    --------
    >>> validation_path("run/fits.json").as_posix()
    'run/fits.validation.csv'
    """
    p = Path(fits_path)
    return p.with_name(p.stem + ".validation.csv")


def validate_fits(fits, heldout, *, out=None):
    """Accuracy of fitted surfaces on held-out trials.

    Parameters
    ----------
    fits : FitSet, str or Path
        The surfaces, or their FITS.json.
    heldout : pandas.DataFrame, str or Path
        Held-out trials, or their dataset CSV.
    out : str or Path, optional
        Write the table there as CSV.

    Returns
    -------
    table : pandas.DataFrame
        RMSE, normalised RMSE, MAE, bias and 95 % coverage per metric, over
        all heights and per band between fitted heights.
    counts : dict
        ``n_rows``, ``n_failed`` and ``n_outside`` (beyond the fitted heights).
    """
    from surrogate._atomic import write_text
    from surrogate._paths import refuse_overwrite
    from surrogate.surfaces.validation import validate_heldout

    refuse_overwrite({"--out": out}, {"FITS": _path(fits), "HELDOUT": _path(heldout)})
    table, counts = validate_heldout(_fitset(fits), _frame(heldout))
    if out is not None:
        write_text(Path(out), table.to_csv(index=False, float_format="%.10g"))
    return table, counts


def fit_dataset(data, options: FitOptions | None = None, *, out=None, figures=None,
                heldout=None, validation_out=None):
    """Fit every metric at every obstacle height of a dataset; write the results.

    Parameters
    ----------
    data : pandas.DataFrame, str or Path
        One row per trial, or the dataset CSV.
    options : FitOptions, optional
        Fit settings (default: :class:`FitOptions`).
    out : str or Path, optional
        Write the fits there as portable JSON (FITS.json).
    figures : str or Path, optional
        Write the surface, parity and residual figures (PNG) into this
        directory; it is checked before the fit and created after it, so that
        an error leaves no directory behind.
    heldout : pandas.DataFrame, str or Path, optional
        Held-out trials to validate the fits on (:func:`validate_fits`).
    validation_out : str or Path, optional
        Where the validation table goes (default: :func:`validation_path`
        of ``out``; not written when both are omitted).

    Returns
    -------
    FitSet
    """
    from surrogate._paths import check_creatable_dir, check_name_length, refuse_overwrite
    from surrogate.errors import InputError
    from surrogate.surfaces.fitset import FitSet

    opts = options or FitOptions()
    refuse_overwrite({"--out": out, "--figures": figures, "validation": validation_out},
                     {"DATA": _path(data), "HELDOUT": _path(heldout)})
    if out is not None:
        check_name_length(out, "--out")
        if not Path(out).parent.is_dir():
            raise InputError(f"--out directory {str(Path(out).parent)!r} does not exist; "
                             "create it first")
    if figures is not None:  # checked now, created only once the fit has succeeded
        check_creatable_dir(figures, "--figures")
    df = _frame(data)
    fs = FitSet.fit_dataset(
        df, seed=opts.seed, cv_folds=opts.cv_folds, models=dict(opts.models),
        normalize=opts.normalize, robust=opts.robust, nonnegative=opts.nonnegative,
        select=opts.select, gp=opts.gp, decision=opts.decision,
    )
    if figures is not None:  # figures first: no FITS.json without its figures
        from surrogate.surfaces.plots import write_figures

        Path(figures).mkdir(parents=True, exist_ok=True)
        write_figures(fs, df, figures)
    if out is not None:
        fs.to_json(out)
    if heldout is not None:
        if validation_out is None and out is not None:
            validation_out = validation_path(out)
        validate_fits(fs, heldout, out=validation_out)
    return fs
