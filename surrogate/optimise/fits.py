"""The surrogate models the optimiser reads, and a small container for them.

The optimiser works with any object that follows the fit-set contract of
:class:`surrogate.surfaces.FitSet` (``metrics``, ``ho_levels_m``,
``dxw_limit_m``, ``variables``, ``has_torque_factor``, ``design_box``,
``polynomial``, ``predict``, ``predict_interval``, ``digest``).
:class:`PolynomialFits` is such an object built from explicit coefficients:
response surfaces published as coefficient tables, or fitted elsewhere.
:func:`demo_fits` returns one with the paper's term structure.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from surrogate._atomic import write_text
from surrogate.checks import check_fit_contract
from surrogate.errors import InputError
from surrogate.paper import (
    CAV_MAX_NS_MM,
    CAV_MIN_NS_MM,
    TABLE1_HO_WR,
    TABLE1_VC_M_S,
    WHEEL_RADIUS_M,
)

__all__ = [
    "DELTA_EC",
    "PITCH",
    "PITCH_TAU",
    "CDWO",
    "DXW",
    "WHEEL_RADIUS_M",
    "PolynomialFits",
    "demo_fits",
    "load_fits",
    "check_fits",
]

DELTA_EC = "delta_ec_j"
PITCH = "pitch_rate_t2_rad_s"
PITCH_TAU = "pitch_rate_t2_rad_s@tau"
CDWO = "cdwo_s"
DXW = "dxw_max_m"
KNOWN_METRICS = (DELTA_EC, PITCH, CDWO, DXW, PITCH_TAU)
VC, CAV, TAU = "vc_m_s", "cav_ns_mm", "tau_nm"
SCHEMA = "surrogate.polynomial_fits"


class PolynomialFits:
    """Response surfaces given as polynomial coefficients per obstacle height.

    Each metric is a polynomial in its variables (``vc_m_s``, ``cav_ns_mm``
    and, for a torque-aware model, ``tau_nm``) whose coefficients are given at
    every fitted obstacle height; between two heights the coefficients are
    interpolated linearly, so the model there is still one polynomial.

    Parameters
    ----------
    ho_levels_m : sequence of float
        Fitted obstacle heights, strictly increasing (m).
    models : mapping
        ``metric -> {"variables": (...), "exponents": [[...], ...],
        "coef": [[...] per height]}``; exponents are integers, one row per
        term and one column per variable.
    dxw_limit_m : float
        Wheel-centre travel limit 8/3 dL (m).
    design_box : mapping
        ``variable -> (low, high)``: the range the data covered.
    residual_sd : mapping, optional
        ``metric -> standard deviation`` of the residuals; with it
        ``predict_interval`` returns ``prediction +- z sd`` (a
        constant-width band), without it that method raises
        :class:`~surrogate.errors.InputError`.

    Examples
    --------
    >>> fits = demo_fits()
    >>> fits.metrics
    ('delta_ec_j', 'pitch_rate_t2_rad_s', 'cdwo_s', 'dxw_max_m')
    >>> float(fits.predict("delta_ec_j", 0.0745, [[15.0, 6.4]])[0]) > 50
    True
    """

    def __init__(self, ho_levels_m, models, dxw_limit_m, design_box, residual_sd=None):
        levels = np.asarray(ho_levels_m, dtype=float)
        if levels.ndim != 1 or levels.size < 1 or np.any(np.diff(levels) <= 0):
            raise InputError(
                f"ho_levels_m must be a strictly increasing list of heights, got {levels.tolist()}"
            )
        self.ho_levels_m = levels
        self._models = {}
        for metric, spec in models.items():
            variables = tuple(spec["variables"])
            exps = np.asarray(spec["exponents"], dtype=int)
            coef = np.asarray(spec["coef"], dtype=float)
            if exps.ndim != 2 or exps.shape[1] != len(variables):
                raise InputError(
                    f"model {metric!r}: exponents must have one column per variable "
                    f"{variables}, got shape {exps.shape}"
                )
            if coef.shape != (levels.size, exps.shape[0]):
                raise InputError(
                    f"model {metric!r}: coef must have one row per height and one column per "
                    f"term, shape {(levels.size, exps.shape[0])}, got {coef.shape}"
                )
            if not np.all(np.isfinite(coef)):
                raise InputError(f"model {metric!r}: coefficients must be finite")
            self._models[metric] = (variables, exps, coef)
        self.dxw_limit_m = float(dxw_limit_m)
        self.design_box = {k: (float(v[0]), float(v[1])) for k, v in design_box.items()}
        self._sd = {k: float(v) for k, v in (residual_sd or {}).items()}
        check_fit_contract(self, "polynomial fits")

    # -- the fit-set contract --------------------------------------------------
    @property
    def metrics(self) -> tuple[str, ...]:
        return tuple(self._models)

    @property
    def has_torque_factor(self) -> bool:
        return any(TAU in v for v, _, _ in self._models.values())

    def variables(self, metric: str) -> tuple[str, ...]:
        return self._model(metric)[0]

    def _model(self, metric):
        try:
            return self._models[metric]
        except KeyError:
            raise InputError(
                f"fits have no model for {metric!r}; known: {', '.join(self._models)}"
            ) from None

    def polynomial(self, metric: str, ho_m: float):
        """Exponents and coefficients of ``metric`` at obstacle height ``ho_m``."""
        variables, exps, coef = self._model(metric)
        lv = self.ho_levels_m
        h = float(ho_m)
        tol = 1e-12 * max(1.0, abs(lv[-1]))
        if not (lv[0] - tol <= h <= lv[-1] + tol):
            raise InputError(
                f"ho_m must be within the fitted heights [{lv[0]:g}, {lv[-1]:g}] m, got {h:g}"
            )
        if lv.size == 1:
            return exps.copy(), coef[0].copy()
        h = min(max(h, lv[0]), lv[-1])
        j = int(np.clip(np.searchsorted(lv, h, side="right") - 1, 0, lv.size - 2))
        w = (h - lv[j]) / (lv[j + 1] - lv[j])
        return exps.copy(), (1.0 - w) * coef[j] + w * coef[j + 1]

    def predict(self, metric: str, ho_m: float, X) -> np.ndarray:
        exps, coef = self.polynomial(metric, ho_m)
        X = np.atleast_2d(np.asarray(X, dtype=float))
        return (X[:, None, :] ** exps[None, :, :]).prod(axis=2) @ coef

    def predict_interval(self, metric, ho_m, X, level=0.95, kind="observation"):
        if metric not in self._sd:
            raise InputError(
                f"fits carry no residual statistics for {metric!r}, so there is no prediction "
                "interval; set constraint.margin = 'none' or use fits from 'surrogate fit'"
            )
        from scipy.stats import norm

        yhat = self.predict(metric, ho_m, X)
        half = norm.ppf(0.5 + level / 2.0) * self._sd[metric]
        return yhat - half, yhat + half

    def to_dict(self) -> dict:
        return {
            "schema": SCHEMA,
            "schema_version": 1,
            "ho_levels_m": self.ho_levels_m.tolist(),
            "dxw_limit_m": self.dxw_limit_m,
            "design_box": {k: list(v) for k, v in self.design_box.items()},
            "residual_sd": dict(self._sd),
            "models": {
                m: {"variables": list(v), "exponents": e.tolist(), "coef": c.tolist()}
                for m, (v, e, c) in self._models.items()
            },
        }

    def digest(self) -> str:
        blob = json.dumps(self.to_dict(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(blob.encode()).hexdigest()

    def to_json(self, path) -> None:
        """Write the fits as JSON (atomically)."""
        write_text(Path(path), json.dumps(self.to_dict(), indent=1))

    @classmethod
    def from_dict(cls, data: Mapping) -> PolynomialFits:
        try:
            return cls(
                data["ho_levels_m"], data["models"], data["dxw_limit_m"], data["design_box"],
                data.get("residual_sd"),
            )
        except KeyError as exc:
            raise InputError(f"polynomial fits: missing key {exc.args[0]!r}") from None

    @classmethod
    def from_json(cls, path) -> PolynomialFits:
        return cls.from_dict(json.loads(Path(path).read_text()))


def load_fits(path):
    """Load fits from JSON: :class:`PolynomialFits` or :class:`surrogate.surfaces.FitSet`."""
    p = Path(path)

    def non_finite(token):
        raise InputError(f"{p}: holds the non-finite number {token}; surrogate coefficients "
                         "must be finite — refit with 'surrogate fit'")

    try:
        data = json.loads(p.read_text(), parse_constant=non_finite)
    except FileNotFoundError:
        raise InputError(f"fits file {str(p)!r} does not exist; pass the JSON written by "
                         "'surrogate fit'") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise InputError(f"{p}: not valid JSON ({exc}); pass the JSON written by "
                         "'surrogate fit'") from None
    if isinstance(data, dict) and data.get("schema") == SCHEMA:
        return PolynomialFits.from_dict(data)
    try:
        from surrogate.surfaces import FitSet
    except ImportError:
        raise InputError(f"{p}: not a polynomial-fits file and surrogate.surfaces.FitSet is "
                         "not available to read it") from None
    return FitSet.from_json(p)


def check_fits(fits) -> str:
    """Check that ``fits`` has every model the optimiser needs; return the pitch metric.

    Raises
    ------
    InputError
        A metric is missing or a model has variables the optimiser cannot use.
    """
    check_fit_contract(fits)
    metrics = tuple(fits.metrics)
    pitch = PITCH_TAU if (fits.has_torque_factor and PITCH_TAU in metrics) else PITCH
    for m in (DELTA_EC, pitch, CDWO, DXW):
        if m not in metrics:
            raise InputError(
                f"fits are missing the {m!r} model (they have {', '.join(metrics) or 'none'}); "
                "refit with every metric of the study"
            )
    for m in (DELTA_EC, CDWO, DXW):
        v = tuple(fits.variables(m))
        if set(v) != {VC, CAV}:
            raise InputError(
                f"model {m!r} must depend on ({VC}, {CAV}) only, got {v}; only the pitch "
                "model may depend on tau_nm"
            )
    v = tuple(fits.variables(pitch))
    if not ({VC, CAV} <= set(v) <= {VC, CAV, TAU}):
        raise InputError(f"model {pitch!r} must depend on ({VC}, {CAV}[, {TAU}]), got {v}")
    return pitch


def _paper_like_models(levels_frac):
    """Coefficients with the paper's term structure and reported trends."""
    phis = np.asarray(levels_frac, dtype=float)
    # dEc: poly21, terms 1, vc, cav, vc^2, vc*cav (eq. 2)
    ec_e = [[0, 0], [1, 0], [0, 1], [2, 0], [1, 1]]
    ec = [[2.0 * f, 0.5 * f, 0.8 * f, 0.25 * f, 0.3 * f * (0.8 + 0.2 * f)] for f in phis]
    # pitch: poly32 (eq. 3); parabolic in cav with its maximum between 3.2 and 6.4
    pr_e = [[0, 0], [1, 0], [0, 1], [2, 0], [1, 1], [0, 2], [3, 0], [2, 1], [1, 2]]
    pr = []
    for f in phis:
        g = f * (0.7 + 0.3 * f)
        pr.append([-2.5 * f, 0.6 * g, 0.05 * g, 0.01 * g, 0.1 * g, -0.01 * g, 0.0005 * g,
                   0.004 * g, -0.012 * g])
    # CDWO: poly23 (eq. 4), in seconds
    cd_e = [[0, 0], [1, 0], [0, 1], [2, 0], [1, 1], [0, 2], [2, 1], [1, 2], [0, 3]]
    cd = []
    for f in phis:
        k = 1e-3 * (0.6 + 0.4 * f)
        cd.append([24 * k, -1.0 * k, -3.0 * k, 0.055 * k, 0.12 * k, 0.3 * k, -0.012 * k,
                   0.001 * f * k, -0.012 * k])
    # wheel-centre travel: poly22 in (vc, cav), decreasing with cav
    dx_e = [[0, 0], [1, 0], [0, 1], [2, 0], [1, 1], [0, 2]]
    dx = []
    for f in phis:
        k = 0.3 + 1.3 * f * f
        dx.append([0.004 * k, 0.0035 * k, -0.0012 * k, 0.00012 * k, -0.0009 * k, 0.0009 * k])
    var2 = (VC, CAV)
    return {
        DELTA_EC: {"variables": var2, "exponents": ec_e, "coef": ec},
        PITCH: {"variables": var2, "exponents": pr_e, "coef": pr},
        CDWO: {"variables": var2, "exponents": cd_e, "coef": cd},
        DXW: {"variables": var2, "exponents": dx_e, "coef": dx},
    }


def demo_fits(torque_factor: bool = False, residual_sd: bool = True) -> PolynomialFits:
    """Illustrative fits with the paper's term structure (not fitted to data).

    ΔEc is poly21, the pitch rate poly32, CDWO poly23 and Δx_w poly22 in
    (vc, c_AV) at the paper's heights 25, 50, 80, 90 and 100 % of the wheel
    radius; their coefficients follow the trends of the paper's section 3.2.
    With ``torque_factor`` a pitch model in (vc, c_AV, τ) is added, quadratic
    in τ. Used by the examples, tests and benchmarks.

    Examples
    --------
    >>> fits = demo_fits(torque_factor=True)
    >>> fits.has_torque_factor, fits.variables("pitch_rate_t2_rad_s@tau")
    (True, ('vc_m_s', 'cav_ns_mm', 'tau_nm'))
    """
    frac = TABLE1_HO_WR
    models = _paper_like_models(frac)
    box = {VC: (TABLE1_VC_M_S[0], TABLE1_VC_M_S[-1]), CAV: (CAV_MIN_NS_MM, CAV_MAX_NS_MM)}
    if torque_factor:
        pr = models[PITCH]
        e3 = [list(e) + [0] for e in pr["exponents"]] + [[0, 0, 1], [1, 0, 1], [0, 1, 1],
                                                          [0, 0, 2]]
        coef = []
        for f, c in zip(frac, pr["coef"], strict=True):
            coef.append(list(c) + [-6.0 * f, -0.25 * f, 0.3 * f, 3.0 * f])
        models[PITCH_TAU] = {"variables": (VC, CAV, TAU), "exponents": e3, "coef": coef}
        box[TAU] = (0.0, 1.2)
    sd = None
    if residual_sd:
        sd = {DELTA_EC: 1.0, PITCH: 0.3, CDWO: 4e-4, DXW: 1.5e-3}
        if torque_factor:
            sd[PITCH_TAU] = 0.3
    return PolynomialFits(
        [f * WHEEL_RADIUS_M for f in frac], models, dxw_limit_m=8.0 / 3.0 * 0.015,
        design_box=box, residual_sd=sd,
    )
