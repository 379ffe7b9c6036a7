"""Load-time checks of crossing tables and fits: types, shapes, finiteness, ranges.

Every table and every set of fits is checked here when it is read (and
again before it is exported), so that the optimiser, the exporters, the
verification and the library API accept the same things:

* a table has at least two strictly increasing, positive, finite
  breakpoints on each axis, one finite c_AV and τ per cell, every c_AV
  inside the damper range and every τ in ``[0, motor limit]`` (the ranges
  of the config the table was optimised with, or the defaults), finite
  fallbacks inside the same ranges;
* table metadata is a JSON object whose provenance strings are short
  identifiers (:func:`safe_text`): text that reaches generated C, JSON or
  DCM is whitelisted, never pasted;
* a fitted surface has one finite coefficient per term, integer
  non-negative exponents with one column per variable, a positive height.

Every failure is a one-line :class:`~surrogate.errors.InputError`.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping

import numpy as np

from surrogate.errors import InputError

__all__ = [
    "SYMBOL_PREFIX",
    "check_prefix",
    "check_seed",
    "safe_text",
    "finite_number",
    "check_breakpoint_axis",
    "table_limits",
    "check_table_meta",
    "check_table",
    "check_surface_fit",
    "check_fit_contract",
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


def check_breakpoint_axis(values, what: str) -> np.ndarray:
    """A 1-D array of at least 2 finite, positive, strictly increasing breakpoints."""
    try:
        a = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{what} must be a list of numbers") from None
    if a.ndim != 1 or a.size < 2:
        raise InputError(f"{what} must list at least 2 breakpoints, got {a.size}")
    if not np.all(np.isfinite(a)):
        raise InputError(f"{what} must be finite, got {a[~np.isfinite(a)][0]}")
    if a[0] <= 0:
        raise InputError(f"{what} must be positive, got {a[0]:g}; use breakpoints above 0")
    if np.any(np.diff(a) <= 0):
        i = int(np.nonzero(np.diff(a) <= 0)[0][0])
        raise InputError(f"{what} must be strictly increasing, got {a[i]:g} then "
                         f"{a[i + 1]:g}")
    return a


def table_limits(meta: Mapping) -> dict:
    """Damper range and largest torque of a table: from its config, else the defaults."""
    from surrogate._typedconfig import from_mapping
    from surrogate.optimise.config import DamperConfig, TorqueConfig

    cfg = meta.get("config") if isinstance(meta, Mapping) else None
    cfg = cfg if isinstance(cfg, Mapping) else {}
    damper, torque = cfg.get("damper", {}), cfg.get("torque", {})
    try:
        d = from_mapping(DamperConfig, damper if isinstance(damper, Mapping) else {},
                         prefix="config.damper", source="table metadata")
        t = from_mapping(TorqueConfig, torque if isinstance(torque, Mapping) else {},
                         prefix="config.torque", source="table metadata")
    except InputError as exc:
        raise InputError(f"{exc}; regenerate the table with 'surrogate optimise'") from None
    tau_max = max(t.motor_limit_nm, t.tau_max_nm or 0.0, t.tau_min_nm or 0.0)
    return {"cav": (d.cav_min_ns_mm, d.cav_max_ns_mm), "tau": (0.0, tau_max)}


_TOL = 1e-9
#: Highest power of one variable in a fitted surface.
MAX_DEGREE = 10


def check_table_meta(meta, source: str = "table metadata") -> dict:
    """Check a table's metadata (a JSON object); return it.

    Provenance strings must pass :func:`safe_text`; the fallback must be an
    object of finite numbers inside the table's ranges.
    """
    if not isinstance(meta, Mapping):
        raise InputError(f"{source} must be a JSON object, got {type(meta).__name__}; "
                         "regenerate it with 'surrogate optimise'")
    for key in ("method", "tau_source", "table_sha256", "table_sha256_read", "fits_sha256",
                "config_sha256"):
        if key in meta and meta[key] is not None:
            safe_text(meta[key], f"{source}: {key}")
    lim = table_limits(meta)
    fb = meta.get("fallback", {})
    if not isinstance(fb, Mapping):
        raise InputError(f"{source}: fallback must be an object with cav_ns_mm and tau_nm, "
                         f"got {fb!r}; regenerate it with 'surrogate optimise'")
    (clo, chi), (tlo, thi) = lim["cav"], lim["tau"]
    fix = "regenerate the table with 'surrogate optimise'"
    if "cav_ns_mm" in fb:
        finite_number(fb["cav_ns_mm"], f"{source}: fallback.cav_ns_mm (damper range)",
                      clo - _TOL, chi + _TOL, fix)
    if "tau_nm" in fb:
        finite_number(fb["tau_nm"], f"{source}: fallback.tau_nm (motor limit)", tlo - _TOL,
                      thi + _TOL, fix)
    return meta


def check_table(table, source: str = "table") -> None:
    """Check a :class:`~surrogate.optimise.table.CrossingTable` completely.

    Raises
    ------
    InputError
        Breakpoints, shape, a non-finite value, a c_AV outside the damper range
        or a τ outside ``[0, motor limit]``, or bad metadata.
    """
    vc = check_breakpoint_axis(table.vc_m_s, f"{source}: vc_m_s breakpoints")
    ho = check_breakpoint_axis(table.ho_m, f"{source}: ho_m breakpoints")
    meta = check_table_meta(table.meta, f"{source} metadata")
    frame = table.frame
    n = vc.size * ho.size
    if len(frame) != n:
        raise InputError(f"{source}: {len(frame)} cells do not form the {vc.size} x {ho.size} "
                         "grid of its breakpoints")
    lim = table_limits(meta)
    for col, (lo, hi), rule in (("cav_ns_mm", lim["cav"], "the damper range"),
                                ("tau_nm", lim["tau"], "[0, motor limit]")):
        if col not in frame.columns:
            raise InputError(f"{source}: column {col!r} is missing")
        try:
            v = np.asarray(frame[col], dtype=float)
        except (TypeError, ValueError):
            raise InputError(f"{source}: column {col!r} must hold numbers only") from None
        bad = ~np.isfinite(v)
        if bad.any():
            raise InputError(f"{source}: column {col!r} holds the non-finite value "
                             f"{v[bad][0]} (row {int(np.argmax(bad))}); regenerate the table")
        out = (v < lo - _TOL) | (v > hi + _TOL)
        if out.any():
            i = int(np.argmax(out))
            raise InputError(f"{source}: {col} = {v[i]:g} (row {i}) is outside {rule} "
                             f"[{lo:g}, {hi:g}]; regenerate the table with 'surrogate "
                             "optimise' or fix the damper/torque config in its metadata")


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
