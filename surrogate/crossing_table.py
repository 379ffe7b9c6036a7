"""The crossing table: its type, schema, torque-policy codes, I/O, validation and fallbacks.

A :class:`CrossingTable` holds one row per (vc, hO) breakpoint cell (rows
vc-major) with the chosen c_AV and τ, the predicted metrics, feasibility and
the binding constraints (:data:`TABLE_COLUMNS`), and a ``meta`` dict with its
provenance. :meth:`CrossingTable.to_csv` writes it with a JSON sidecar,
:func:`read_table` reads it back, and :func:`check_table` checks it whenever
it is read, exported or verified:

* each axis has 2 to :data:`MAX_BREAKPOINTS` positive, finite, strictly
  increasing breakpoints (:func:`check_breakpoints`, the one rule for
  tables and for the optimiser's grid);
* each cell has one finite c_AV inside the damper range and one finite τ in
  ``[0, motor limit]``; the ranges are the table's own ``meta["limits"]``,
  else those of the config in its metadata, else the defaults
  (:func:`table_limits`);
* provenance strings in the metadata are short identifiers
  (``surrogate.checks.safe_text``), and the fallbacks are finite
  numbers inside the same ranges.

A table with a ``torque_policy`` column holds a policy per cell:
:data:`POLICY_CONSTANT` (a constant wheel torque τ) or :data:`POLICY_HOLD`
(the drive holds the speed), coded as :data:`POLICY_CODES` in the exports.

Examples
--------
>>> import numpy as np, pandas as pd
>>> vc, ho = np.array([3.0, 6.0]), np.array([0.02, 0.04])
>>> frame = pd.DataFrame({"vc_m_s": np.repeat(vc, 2), "ho_m": np.tile(ho, 2),
...                       "cav_ns_mm": [0.4, 1.0, 2.0, 6.4], "tau_nm": 0.5})
>>> limits = {"cav_ns_mm": [0.4, 6.4], "tau_nm": [0.0, 1.2]}
>>> check_table(table := CrossingTable(frame, vc, ho, {"limits": limits}))
>>> fallbacks(table), policy_fallback(table)
((6.4, 0.0), 0)
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from surrogate import __version__
from surrogate._atomic import write_set
from surrogate.checks import finite_number, safe_text
from surrogate.errors import InputError
from surrogate.paper import CAV_MAX_NS_MM, CAV_MIN_NS_MM

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["CrossingTable", "read_table", "TABLE_SCHEMA", "TABLE_COLUMNS", "UNITS",
           "FALLBACK_SCORE", "MAX_BREAKPOINTS", "MOTOR_TORQUE_LIMIT_NM", "POLICY_CONSTANT",
           "POLICY_HOLD", "POLICY_CODES", "SCHEMA_VERSION", "table_meta", "check_breakpoints",
           "table_limits", "check_table_meta", "check_table", "policy_codes", "policy_fallback",
           "policy_midpoints", "fallbacks", "provenance"]

TABLE_SCHEMA = "surrogate.crossing_table"
#: Version of the table's schema (columns and metadata).
SCHEMA_VERSION = 1
#: Columns of every table, in order (a table with torque policies has more after them).
TABLE_COLUMNS = (
    "vc_m_s", "ho_m", "cav_ns_mm", "tau_nm", "feasible", "binding", "reason",
    "tau_source", "tau_min_nm", "tau_max_nm",
    "delta_ec_j", "pitch_rate_t2_rad_s", "cdwo_s", "dxw_max_m", "dxw_margin_m", "dxw_limit_m",
    "score",
)
#: Unit of each numeric column.
UNITS = {
    "vc_m_s": "m/s", "ho_m": "m", "cav_ns_mm": "N s/mm", "tau_nm": "N m",
    "tau_min_nm": "N m", "tau_max_nm": "N m", "delta_ec_j": "J",
    "pitch_rate_t2_rad_s": "rad/s", "cdwo_s": "s", "dxw_max_m": "m", "dxw_margin_m": "m",
    "dxw_limit_m": "m", "score": "1",
}
#: ``score`` of a cell that holds the fallback point instead of a chosen one.
FALLBACK_SCORE = -1.0
#: Most breakpoints of one table axis.
MAX_BREAKPOINTS = 1000
#: Torque limit of one wheel motor (N m): the default largest τ of a table.
MOTOR_TORQUE_LIMIT_NM = 1.2

#: Torque policy: a constant wheel torque τ from t1 to t2.
POLICY_CONSTANT = "constant"
#: Torque policy: the drive holds the speed.
POLICY_HOLD = "hold-speed"
#: Integer code of each torque policy in the exports (C, DCM, MAT, CSV matrix).
POLICY_CODES = {POLICY_CONSTANT: 1, POLICY_HOLD: 0}

_TOL = 1e-9
_REGENERATE = "regenerate the table with 'surrogate optimise'"


def check_breakpoints(values, name: str) -> np.ndarray:
    """The breakpoints of one table axis as an array, checked.

    Parameters
    ----------
    values : array-like
        2 to :data:`MAX_BREAKPOINTS` positive, finite, strictly increasing numbers.
    name : str
        What they are, for the message.

    Raises
    ------
    InputError
        Any of the rules broken.

    Examples
    --------
    >>> check_breakpoints([3.0, 6.0], "grid.vc_m_s")
    array([3., 6.])
    >>> check_breakpoints([3.0, 3.0], "grid.vc_m_s")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    surrogate.errors.InputError: grid.vc_m_s must be strictly increasing, got 3 then 3 ...
    """
    try:
        a = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a list of numbers") from None
    if a.ndim == 1 and a.size > MAX_BREAKPOINTS:
        raise InputError(f"{name} has {a.size} breakpoints, more than the {MAX_BREAKPOINTS} a "
                         "table may have on one axis; use fewer")
    if a.ndim != 1 or a.size < 2:
        got = ", ".join(f"{x:g}" for x in np.ravel(a))
        raise InputError(f"{name} must list at least 2 breakpoints, got [{got}]; "
                         "give two or more increasing values")
    if not np.all(np.isfinite(a)):
        got = ", ".join(f"{x:g}" for x in np.ravel(a))
        raise InputError(f"{name} must be finite, got [{got}]; remove NaN and inf")
    if a[0] <= 0:
        raise InputError(f"{name} must be positive, got {a[0]:g}; use breakpoints above 0")
    bad = np.nonzero(np.diff(a) <= 0)[0]
    if bad.size:
        i = int(bad[0])
        raise InputError(
            f"{name} must be strictly increasing, got {a[i]:g} then {a[i + 1]:g} "
            f"(positions {i} and {i + 1}); sort them and drop duplicates"
        )
    return a


def table_meta(*, fits_sha256: str, config: dict, config_sha256: str, limits: Mapping,
               method: str, pitch_model: str, tau_source: str) -> dict:
    """The schema, provenance and limits entries of a new table's metadata.

    ``limits`` (``{"cav_ns_mm": [low, high], "tau_nm": [0, motor limit]}``) are
    the ranges :func:`check_table` holds the table's values to; the digests,
    ``config``, ``method``, ``pitch_model`` and ``tau_source`` say where it
    comes from.
    """
    return {
        "schema": TABLE_SCHEMA,
        "schema_version": SCHEMA_VERSION,
        "surrogate_version": __version__,
        "fits_sha256": fits_sha256,
        "config_sha256": config_sha256,
        "config": config,
        "limits": {k: [float(x) for x in v] for k, v in limits.items()},
        "method": method,
        "pitch_model": pitch_model,
        "tau_source": tau_source,
    }


def _sha(text: str) -> str:
    """SHA-256 of ``text`` (UTF-8), in hex."""
    return hashlib.sha256(text.encode()).hexdigest()


@dataclass
class CrossingTable:
    """A lookup table over vc x hO breakpoints (rows vc-major: all hO for the first vc, ...).

    Attributes
    ----------
    frame : pandas.DataFrame
        One row per cell, columns :data:`TABLE_COLUMNS`.
    vc_m_s, ho_m : ndarray
        Breakpoints.
    meta : dict
        Provenance (fits and config digests), method, limits, fallback values, timing.
    """

    frame: pd.DataFrame
    vc_m_s: np.ndarray
    ho_m: np.ndarray
    meta: dict = field(default_factory=dict)

    def grid(self, column: str) -> np.ndarray:
        """Column as an array ``(len(vc_m_s), len(ho_m))``."""
        v = self.frame[column].to_numpy()
        return v.reshape(self.vc_m_s.size, self.ho_m.size)

    def csv_text(self) -> str:
        """The CSV text :meth:`to_csv` writes."""
        df = self.frame.copy()
        df["feasible"] = df["feasible"].astype(bool)
        return df.to_csv(index=False, float_format="%.17g", lineterminator="\n")

    def to_csv(self, path) -> tuple[Path, Path]:
        """Write ``path`` (CSV) and its sidecar ``<stem>.meta.json``, atomically."""
        path = Path(path)
        if path.suffix.lower() != ".csv":
            raise InputError(f"table file must end in .csv, got {str(path)!r}")
        meta_path = path.with_suffix(".meta.json")
        text = self.csv_text()
        meta = dict(self.meta)
        meta["table_sha256"] = _sha(text)
        # the table and its sidecar appear together or not at all
        write_set({path: text, meta_path: json.dumps(meta, indent=1, sort_keys=True)})
        return path, meta_path


def _read_frame(path: Path, text: str):
    """The CSV text of a table as a frame sorted vc-major, with its breakpoints."""
    from io import StringIO

    import pandas as pd

    try:
        df = pd.read_csv(StringIO(text))
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: not a readable CSV table ({exc})") from None
    for col in ("vc_m_s", "ho_m", "cav_ns_mm", "tau_nm"):
        if col not in df.columns:
            raise InputError(f"{path}: column {col!r} is missing; write the table with "
                             "'surrogate optimise'")
        if not np.all(np.isfinite(pd.to_numeric(df[col], errors="coerce"))):
            raise InputError(f"{path}: column {col!r} must hold finite numbers only")
    vc = np.unique(df["vc_m_s"].to_numpy(float))
    ho = np.unique(df["ho_m"].to_numpy(float))
    check_breakpoints(vc, f"{path}: vc_m_s breakpoints")
    check_breakpoints(ho, f"{path}: ho_m breakpoints")
    if len(df) != vc.size * ho.size:
        raise InputError(f"{path}: {len(df)} rows do not form a full {vc.size} x {ho.size} "
                         "grid of vc_m_s x ho_m")
    df = df.sort_values(["vc_m_s", "ho_m"], kind="stable").reset_index(drop=True)
    if not (np.array_equal(df["vc_m_s"].to_numpy(float), np.repeat(vc, ho.size))
            and np.array_equal(df["ho_m"].to_numpy(float), np.tile(ho, vc.size))):
        raise InputError(f"{path}: rows do not form a full grid of vc_m_s x ho_m")
    if "feasible" in df.columns:
        df["feasible"] = df["feasible"].astype(str).str.lower().isin(["true", "1"])
    else:
        df["feasible"] = True
    if "torque_policy" in df.columns:
        bad = sorted({str(v) for v in df["torque_policy"]} - set(POLICY_CODES))  # NaN: 'nan'
        if bad:
            raise InputError(f"{path}: column 'torque_policy' has the value {bad[0]!r}; "
                             f"allowed: {', '.join(POLICY_CODES)}")
    return df, vc, ho


def read_table(path) -> CrossingTable:
    """Read a table written by :meth:`CrossingTable.to_csv` (its sidecar is optional).

    Raises
    ------
    InputError
        Missing file or column, a file that is not UTF-8 text, non-finite values, a grid
        that is not full and strictly increasing, values outside the table's limits.
    """
    path = Path(path)
    try:
        data = path.read_bytes()
    except (FileNotFoundError, IsADirectoryError) as exc:
        what = "is a directory" if isinstance(exc, IsADirectoryError) else "does not exist"
        raise InputError(f"table {str(path)!r} {what}; pass a CSV of 'surrogate optimise'") \
            from None
    try:  # universal newlines, as text mode reads it
        text = data.decode("utf-8").replace("\r\n", "\n").replace("\r", "\n")
        why = "it holds NUL bytes" if "\0" in text else ""
    except UnicodeDecodeError as exc:
        text, why = "", f"byte {exc.start} is not UTF-8"
    if why:
        raise InputError(f"table {str(path)!r} is not a text CSV file ({why}); pass the CSV "
                         "written by 'surrogate optimise'")
    df, vc, ho = _read_frame(path, text)
    meta_path = path.with_suffix(".meta.json")
    meta = {}
    if meta_path.exists():
        try:
            meta = json.loads(meta_path.read_text())
        except (json.JSONDecodeError, UnicodeDecodeError) as exc:
            raise InputError(f"{meta_path}: not valid JSON ({exc})") from None
        meta = dict(check_table_meta(meta, str(meta_path)))
    meta.setdefault("table_sha256", _sha(text))
    meta["table_sha256_read"] = _sha(text)
    table = CrossingTable(df, vc, ho, meta)
    check_table(table, str(path))
    return table


# -- validation -------------------------------------------------------------------
def _range(value, what: str) -> tuple[float, float]:
    """``[low, high]`` of two finite numbers with low < high."""
    if isinstance(value, (str, bytes, Mapping)) or not hasattr(value, "__len__") \
            or len(value) != 2:
        raise InputError(f"{what} must be [low, high], got {value!r}; {_REGENERATE}")
    lo, hi = (finite_number(v, what, fix=_REGENERATE) for v in value)
    if not hi > lo:
        raise InputError(f"{what} must be [low, high] with low < high, got [{lo:g}, {hi:g}]; "
                         f"{_REGENERATE}")
    return lo, hi


def _section(cfg: Mapping, name: str) -> Mapping:
    """The section ``name`` of a config mapping (empty when absent or not a mapping)."""
    value = cfg.get(name, {})
    return value if isinstance(value, Mapping) else {}


def _config_limits(meta: Mapping) -> dict:
    """The limits of the optimiser config recorded in ``meta["config"]``, else the defaults."""
    cfg = meta.get("config")
    cfg = cfg if isinstance(cfg, Mapping) else {}
    damper, torque = _section(cfg, "damper"), _section(cfg, "torque")

    def number(section, key, where, default):
        """``section[key]`` (else ``default``) as a number >= 0, or None."""
        value = section.get(key, default)
        if value is None:
            return None
        return finite_number(value, f"config.{where}.{key} (table metadata)", 0.0, None,
                             _REGENERATE)

    lo = number(damper, "cav_min_ns_mm", "damper", CAV_MIN_NS_MM)
    hi = number(damper, "cav_max_ns_mm", "damper", CAV_MAX_NS_MM)
    if not hi > lo:
        raise InputError(f"damper.cav_max_ns_mm must be greater than damper.cav_min_ns_mm "
                         f"({lo:g}), got {hi:g}; {_REGENERATE}")
    motor = number(torque, "motor_limit_nm", "torque", MOTOR_TORQUE_LIMIT_NM)
    tau_max = max(motor, number(torque, "tau_max_nm", "torque", None) or 0.0,
                  number(torque, "tau_min_nm", "torque", None) or 0.0)
    return {"cav_ns_mm": (lo, hi), "tau_nm": (0.0, tau_max)}


def table_limits(meta: Mapping) -> dict:
    """Damper range and τ range of a table.

    Parameters
    ----------
    meta : Mapping
        The table's metadata: its ``limits`` (``{"cav_ns_mm": [low, high],
        "tau_nm": [0, motor limit]}``), else the ``damper`` and ``torque``
        sections of its ``config``, else the defaults (the paper's damper
        range, :data:`MOTOR_TORQUE_LIMIT_NM`).

    Returns
    -------
    dict
        ``{"cav_ns_mm": (low, high), "tau_nm": (low, high)}``.

    Examples
    --------
    >>> table_limits({})
    {'cav_ns_mm': (0.4, 6.4), 'tau_nm': (0.0, 1.2)}
    """
    meta = meta if isinstance(meta, Mapping) else {}
    lim = meta.get("limits")
    if lim is None:
        return _config_limits(meta)
    if not isinstance(lim, Mapping) or not {"cav_ns_mm", "tau_nm"} <= set(lim):
        raise InputError(f"table metadata: limits must be an object with cav_ns_mm and tau_nm, "
                         f"got {lim!r}; {_REGENERATE}")
    return {k: _range(lim[k], f"table metadata: limits.{k}") for k in ("cav_ns_mm", "tau_nm")}


def check_table_meta(meta, source: str = "table metadata") -> dict:
    """Check a table's metadata (a JSON object); return it.

    Provenance strings must pass ``surrogate.checks.safe_text``; the
    limits must be ranges of finite numbers; the fallback must be an object
    of finite numbers inside the table's ranges.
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
    (clo, chi), (tlo, thi) = lim["cav_ns_mm"], lim["tau_nm"]
    if "cav_ns_mm" in fb:
        finite_number(fb["cav_ns_mm"], f"{source}: fallback.cav_ns_mm (damper range)",
                      clo - _TOL, chi + _TOL, _REGENERATE)
    if "tau_nm" in fb:
        finite_number(fb["tau_nm"], f"{source}: fallback.tau_nm (motor limit)", tlo - _TOL,
                      thi + _TOL, _REGENERATE)
    return meta


def check_table(table, source: str = "table") -> None:
    """Check a :class:`CrossingTable` completely.

    Raises
    ------
    InputError
        Breakpoints, shape, a non-finite value, a c_AV outside the damper range
        or a τ outside ``[0, motor limit]``, or bad metadata.
    """
    vc = check_breakpoints(table.vc_m_s, f"{source}: vc_m_s breakpoints")
    ho = check_breakpoints(table.ho_m, f"{source}: ho_m breakpoints")
    meta = check_table_meta(table.meta, f"{source} metadata")
    frame = table.frame
    n = vc.size * ho.size
    if len(frame) != n:
        raise InputError(f"{source}: {len(frame)} cells do not form the {vc.size} x {ho.size} "
                         "grid of its breakpoints")
    lim = table_limits(meta)
    for col, rule in (("cav_ns_mm", "the damper range"), ("tau_nm", "[0, motor limit]")):
        lo, hi = lim[col]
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


# -- policies, fallbacks, provenance ----------------------------------------------------
def policy_codes(table) -> np.ndarray:
    """The torque-policy codes of a table, ``(len(vc), len(ho))`` of int.

    ``torque_policy`` ``"constant"`` -> 1, ``"hold-speed"`` -> 0; a table
    without the column applies its τ everywhere (all 1).
    """
    if "torque_policy" not in table.frame.columns:
        return np.ones((table.vc_m_s.size, table.ho_m.size), dtype=int)
    names = table.grid("torque_policy")
    bad = sorted(set(map(str, np.ravel(names))) - set(POLICY_CODES))
    if bad:
        raise InputError(f"table column 'torque_policy' has the value {bad[0]!r}; allowed: "
                         f"{', '.join(POLICY_CODES)}")
    return np.vectorize(lambda s: POLICY_CODES[str(s)], otypes=[int])(names)


def policy_fallback(table) -> int:
    """Policy code returned for a non-finite input (the table's fallback, else hold-speed)."""
    name = table.meta.get("fallback", {}).get("torque_policy", POLICY_HOLD)
    return POLICY_CODES.get(str(name), POLICY_CODES[POLICY_HOLD])


def policy_midpoints(bp) -> np.ndarray:
    """The policy lookup's cell boundaries, ``(bp[k] + bp[k+1]) / 2`` in double.

    >>> policy_midpoints([3.0, 4.0, 6.0]).tolist()
    [3.5, 5.0]
    """
    b = np.asarray(bp, dtype=float)
    return 0.5 * (b[:-1] + b[1:])


def fallbacks(table) -> tuple[float, float]:
    """(c_AV, τ) returned for a non-finite input: maximum damping, the configured torque."""
    check_table(table)
    fb = table.meta.get("fallback", {})
    cav = fb.get("cav_ns_mm", float(np.max(table.frame["cav_ns_mm"])))
    tau = fb.get("tau_nm", 0.0)
    return (finite_number(cav, "fallback cav_ns_mm"), finite_number(tau, "fallback tau_nm"))


def provenance(table) -> dict:
    """Version, table, fits and config digests, method and τ source of a table.

    Every value is a short identifier (``surrogate.checks.safe_text``):
    provenance is pasted into comments of generated code.
    """
    m = table.meta
    prov = {
        "surrogate_version": __version__,
        "table_sha256": m.get("table_sha256_read") or m.get("table_sha256")
        or _sha(table.csv_text()),
        "fits_sha256": m.get("fits_sha256", "unknown"),
        "config_sha256": m.get("config_sha256", "unknown"),
        "method": m.get("method", "unknown"),
        "tau_source": m.get("tau_source", "unknown"),
    }
    return {k: safe_text(v, f"table metadata {k}") for k, v in prov.items()}

