"""Load-time checks of inputs and fits: types, shapes, finiteness, ranges.

Every set of fits is checked here when it is read, so that the optimiser,
the exporters, the verification and the library API accept the same things;
the checks of a crossing table (:mod:`surrogate.crossing_table`) build on
the generic ones here:

* text that reaches generated C, JSON or DCM is a short identifier
  (:func:`safe_text`), whitelisted, never pasted; a symbol prefix is a C
  identifier (:func:`check_prefix`); a seed fits 32 bits (:func:`check_seed`);
  a number is finite and in range (:func:`finite_number`);
* a fitted surface has one finite coefficient per term, integer
  non-negative exponents with one column per variable, a positive height;
* a height's band between fitted heights is :func:`height_band`'s, for the
  closed-loop check's bands, the calibration's and the refinement's alike.

Every failure is a one-line :class:`~surrogate.errors.InputError`.
"""

from __future__ import annotations

import math
import re

import numpy as np

from surrogate.errors import InputError

#: Interval kinds a robust rule of the optimiser may ask for (``constraint.interval``).
INTERVAL_CHOICES = ("auto", "observation", "conformal")
#: The coverage (fraction of outcomes inside) of a right 95 % interval lies in this range:
#: the ``in_range`` of the held-out validation, the closed-loop check and the report.
COVERAGE_RANGE = (0.90, 0.99)
#: Fewest points (over all heights or in a band of them) for which ``in_range`` is given.
COVERAGE_MIN_POINTS = 20

__all__ = [
    "COVERAGE_MIN_POINTS",
    "COVERAGE_RANGE",
    "INTERVAL_CHOICES",
    "SYMBOL_PREFIX",
    "check_prefix",
    "check_seed",
    "safe_text",
    "finite_number",
    "check_surface_fit",
    "check_fit_contract",
    "height_band",
]

#: Text that may reach generated code: identifiers, hashes, version numbers.
_SAFE = re.compile(r"^[A-Za-z0-9_.:+-]{1,80}$")
#: A C and DCM symbol prefix.
SYMBOL_PREFIX = re.compile(r"^[A-Za-z][A-Za-z0-9_]{0,40}$")


def safe_text(value, what: str) -> str:
    """``value`` if it is a short identifier-like string, else a one-line InputError.

    Examples
    --------
    >>> safe_text("weighted_sum", "method")
    'weighted_sum'
    >>> safe_text("*/ #error x /*", "method")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    surrogate.errors.InputError: method must be 1-80 letters, ..., got '*/ #error x /*'; ...
    """
    if not isinstance(value, str) or not _SAFE.match(value):
        shown = repr(value) if len(repr(value)) <= 60 else repr(value)[:57] + "..."
        raise InputError(f"{what} must be 1-80 letters, digits or '_.:+-', got {shown}; "
                         "regenerate the file with surrogate")
    return value


def check_prefix(prefix, what: str = "prefix") -> str:
    """A C/DCM symbol prefix: a letter, then at most 40 letters, digits or underscores."""
    if not isinstance(prefix, str) or not SYMBOL_PREFIX.match(prefix):
        raise InputError(f"{what} must start with a letter and hold at most 41 letters, "
                         f"digits or underscores, got {prefix!r}")
    return prefix


def check_seed(seed, what: str = "seed") -> int:
    """``seed`` if it is an integer in [0, 2**32 - 1], else a one-line InputError."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) \
            or not 0 <= seed < 2**32:
        raise InputError(f"{what} must be an integer in [0, 4294967295], got {seed!r}; use a "
                         "non-negative seed")
    return int(seed)


def finite_number(value, what: str, lo: float | None = None, hi: float | None = None,
                  fix: str = "") -> float:
    """``value`` as a float if it is a finite number in ``[lo, hi]``, else an InputError."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise InputError(f"{what} must be a number, got {value!r}{'; ' + fix if fix else ''}")
    v = float(value)
    if not math.isfinite(v):
        raise InputError(f"{what} must be finite, got {v}{'; ' + fix if fix else ''}")
    if (lo is not None and v < lo) or (hi is not None and v > hi):
        rng = f"[{'-inf' if lo is None else f'{lo:g}'}, {'inf' if hi is None else f'{hi:g}'}]"
        raise InputError(f"{what} must be in {rng}, got {v:g}{'; ' + fix if fix else ''}")
    return v


#: Highest power of one variable in a fitted surface.
MAX_DEGREE = 10


def check_surface_fit(fit, source: str = "fits") -> None:
    """Check one fitted surface (a :class:`~surrogate.surfaces.record.SurfaceFit`)."""
    where = f"{source}: {fit.metric} at ho_m = {fit.ho_m:g} m"
    fix = "refit with 'surrogate fit'"
    finite_number(fit.ho_m, f"{source}: ho_m of {fit.metric}", 0.0, None, fix)
    if fit.ho_m <= 0:
        raise InputError(f"{where}: the height must be positive; {fix}")
    p = len(fit.names)
    exps = np.asarray(fit.exponents)
    if exps.ndim != 2 or exps.shape != (p, len(fit.variables)):
        raise InputError(f"{where}: exponents must be {p} x {len(fit.variables)} (terms x "
                         f"variables), got shape {exps.shape}; {fix}")
    if np.any(exps < 0) or np.any(exps > MAX_DEGREE):
        raise InputError(f"{where}: exponents must be integers in [0, {MAX_DEGREE}]; {fix}")
    for key in ("coefficients", "ci95_low", "ci95_high"):
        a = np.asarray(getattr(fit, key), dtype=float)
        if a.shape != (p,):
            raise InputError(f"{where}: {key} must hold {p} values (one per term), got "
                             f"{a.size}; {fix}")
    coef = np.asarray(fit.coefficients, dtype=float)
    bad = ~np.isfinite(coef)
    if bad.any():
        k = int(np.argmax(bad))
        raise InputError(f"{where}: coefficient {fit.names[k]} is null or non-finite; {fix}")
    for key, size in (("basis_center", len(fit.variables)), ("basis_scale", len(fit.variables))):
        a = np.asarray(getattr(fit, key), dtype=float)
        if a.size and (a.shape != (size,) or not np.all(np.isfinite(a))):
            raise InputError(f"{where}: {key} must hold {size} finite values; {fix}")
    cov = np.asarray(fit.covariance, dtype=float)
    if cov.size and cov.shape != (p, p):
        raise InputError(f"{where}: covariance must be {p} x {p}, got {cov.shape}; {fix}")


def check_fit_contract(fits, source: str = "fits") -> None:
    """Check the heights, travel limit and design box of any fit-set-like object."""
    fix = "refit with 'surrogate fit'"
    lv = np.asarray(fits.ho_levels_m, dtype=float)
    if lv.ndim != 1 or lv.size < 1 or not np.all(np.isfinite(lv)) or np.any(lv <= 0) \
            or np.any(np.diff(lv) <= 0):
        raise InputError(f"{source}: fitted heights must be positive, finite and strictly "
                         f"increasing, got {lv.tolist()}; {fix}")
    finite_number(fits.dxw_limit_m, f"{source}: dxw_limit_m", 0.0, None, fix)
    if float(fits.dxw_limit_m) <= 0:
        raise InputError(f"{source}: dxw_limit_m must be positive, got {fits.dxw_limit_m}; "
                         f"{fix}")
    box = {}
    for name, b in dict(fits.design_box).items():
        b = tuple(b)
        if len(b) != 2:
            raise InputError(f"{source}: design_box.{name} must be [low, high]; {fix}")
        lo, hi = (finite_number(v, f"{source}: design_box.{name}", fix=fix) for v in b)
        if lo > hi:
            raise InputError(f"{source}: design_box.{name} must be [low, high], got "
                             f"[{lo:g}, {hi:g}]; {fix}")
        box[name] = (lo, hi)
    # every surface predicts finite numbers over the design box (its corners and centre)
    for m in getattr(fits, "metrics", ()):
        names = tuple(fits.variables(m))
        if not all(n in box for n in names):
            continue
        axes = [np.array([box[n][0], 0.5 * (box[n][0] + box[n][1]), box[n][1]]) for n in names]
        X = np.stack([g.ravel() for g in np.meshgrid(*axes, indexing="ij")], axis=1)
        for h in lv:
            with np.errstate(all="ignore"):
                y = np.asarray(fits.predict(m, float(h), X), dtype=float)
            if not np.all(np.isfinite(y)):
                raise InputError(f"{source}: {m} at ho_m = {h:g} m predicts a non-finite value "
                                 f"inside the design box; {fix}")


def height_band(ho_m, levels_m, clip: bool = False) -> np.ndarray:
    """The band of each height between consecutive fitted heights.

    Band ``i`` holds ``levels_m[i] < h <= levels_m[i + 1]`` and the lowest band also
    ``levels_m[0]``: a point at an interior fitted height belongs to the band below it.

    Parameters
    ----------
    ho_m : array-like
        Heights (m).
    levels_m : array-like
        Fitted heights (m), increasing.
    clip : bool, default False
        Give a height outside the fitted range the nearest end band (else -1).

    Returns
    -------
    numpy.ndarray
        The band index of each height (int).

    Examples
    --------
    >>> height_band([0.0, 0.1, 0.15, 0.2, 0.3], [0.0, 0.1, 0.2])
    array([ 0,  0,  1,  1, -1])
    >>> height_band([-0.1, 0.3], [0.0, 0.1, 0.2], clip=True)
    array([0, 1])
    """
    lv = np.asarray(levels_m, dtype=float)
    h = np.atleast_1d(np.asarray(ho_m, dtype=float))
    n_bands = max(lv.size - 1, 1)
    if lv.size == 0:
        return np.zeros(h.size, int) if clip else np.full(h.size, -1)
    b = np.searchsorted(lv, h, side="left") - 1
    b = np.where(h == lv[0], 0, b)
    if clip:
        return np.clip(b, 0, n_bands - 1)
    return np.where((b >= 0) & (b < lv.size - 1), b, -1)
