"""Configuration of the optimiser: one frozen, typed dataclass tree loaded from TOML.

Objective order everywhere (weights, reference point): ΔEc (``delta_ec_j``,
minimised), ``|pitch rate at t2|`` (``pitch_rate_t2_rad_s``, minimised),
CDWO (``cdwo_s``, maximised).
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from surrogate._typedconfig import ConfigMapping, read_toml, spec, typed
from surrogate.checks import INTERVAL_CHOICES
from surrogate.crossing_table import MOTOR_TORQUE_LIMIT_NM, check_breakpoints, table_limits
from surrogate.errors import InputError
from surrogate.paper import CAV_MAX_NS_MM, CAV_MIN_NS_MM, WHEEL_RADIUS_M

__all__ = [
    "GridConfig",
    "DamperConfig",
    "TorqueConfig",
    "ConstraintConfig",
    "MethodConfig",
    "SmoothConfig",
    "SolverConfig",
    "FallbackConfig",
    "OptimiseConfig",
    "load_optimise_config",
    "OBJECTIVES",
    "METHODS",
]

OBJECTIVES = ("delta_ec_j", "pitch_rate_t2_rad_s", "cdwo_s")
METHODS = ("weighted_sum", "asf", "knee", "lexicographic", "epsilon")


def _default_vc():
    return tuple(3.0 + 0.5 * i for i in range(25))


def _default_ho_pct():
    return tuple(25.0 + 5.0 * i for i in range(16))


@typed
@dataclass(frozen=True)
class GridConfig:
    """Breakpoints of the table."""

    vc_m_s: tuple[float, ...] = spec(
        _default_vc(), doc="Vehicle speed breakpoints (strictly increasing).", range=(0.0, None)
    )
    ho_pct_wr: tuple[float, ...] = spec(
        _default_ho_pct(),
        doc="Obstacle height breakpoints in % of the wheel radius (used unless ho_m is set).",
        range=(0.0, None),
    )
    ho_m: tuple[float, ...] = spec(
        (), doc="Obstacle height breakpoints in m; overrides ho_pct_wr when not empty.",
        range=(0.0, None),
    )
    wheel_radius_m: float = spec(
        WHEEL_RADIUS_M, doc="Wheel radius of the vehicle, the unit of ho_pct_wr and the lever "
        "of the torque bounds (paper: 0.0745 m); a study takes its simulated vehicle's.",
        range=(1e-3, 10))

    def __post_init__(self):
        check_breakpoints(self.vc_m_s, "grid.vc_m_s")
        if self.ho_m:
            check_breakpoints(self.ho_m, "grid.ho_m")
        else:
            check_breakpoints(self.ho_pct_wr, "grid.ho_pct_wr")

    @property
    def vc(self) -> np.ndarray:
        return np.asarray(self.vc_m_s, dtype=float)

    @property
    def ho(self) -> np.ndarray:
        if self.ho_m:
            return np.asarray(self.ho_m, dtype=float)
        return np.asarray(self.ho_pct_wr, dtype=float) / 100.0 * self.wheel_radius_m


@typed
@dataclass(frozen=True)
class DamperConfig:
    """Range of the front longitudinal damper (valve and cylinder)."""

    cav_min_ns_mm: float = spec(CAV_MIN_NS_MM, doc="Lowest damping the valve can set.",
                                range=(0.0, None))
    cav_max_ns_mm: float = spec(CAV_MAX_NS_MM, doc="Highest damping the valve can set.",
                                range=(0.0, None))

    def __post_init__(self):
        if not self.cav_max_ns_mm > self.cav_min_ns_mm:
            raise InputError(
                f"damper.cav_max_ns_mm must be greater than damper.cav_min_ns_mm "
                f"({self.cav_min_ns_mm:g}), got {self.cav_max_ns_mm:g}"
            )


@typed
@dataclass(frozen=True)
class TorqueConfig:
    """Torque bounds (quasi-static step climbing) and the τ rule without a torque factor.

    Defaults are those of :class:`surrogate.sim.config.SimConfig`: total
    mass 4.3 kg (chassis 3.0, four wheels 0.2 and hubs 0.1, two front
    sliders 0.05), μ = 1, motor limit 1.2 N m per wheel.
    """

    vehicle_mass_kg: float = spec(4.3, doc="Total vehicle mass.", range=(1e-3, None))
    gravity_m_s2: float = spec(9.81, doc="Gravity.", range=(0.0, None))
    wheel_load_n: float | None = spec(
        None, doc="Vertical load on one wheel; default mass * g / 4 (load split evenly).",
        range=(0.0, None),
    )
    mu: float = spec(1.0, doc="Tyre-obstacle friction coefficient (paper: mu_s = 1).",
                     range=(0.0, 10.0))
    motor_limit_nm: float = spec(MOTOR_TORQUE_LIMIT_NM, doc="Motor torque limit per wheel.",
                                 range=(0.0, None))
    tau_min_nm: float | None = spec(
        None, doc="Fixed lower torque bound; default from the climbing formula.", range=(0, None)
    )
    tau_max_nm: float | None = spec(
        None, doc="Fixed upper torque bound; default min(slip formula, motor limit).",
        range=(0.0, None),
    )
    rule_fraction: float = spec(
        0.5, doc="Torque-aware fits, a cell whose tau range is empty: tau = tau_min + "
        "rule_fraction * (tau_max - tau_min) (without a torque factor no tau is chosen).",
        range=(0.0, 1.0),
    )


@typed
@dataclass(frozen=True)
class ConstraintConfig:
    """The wheel-travel constraint Δx_w(vc, c_AV) <= 8/3 ΔL."""

    dxw_limit_m: float | None = spec(
        None, doc="Travel limit; default the fits' dxw_limit_m (8/3 dL).", range=(0.0, None)
    )
    margin: str = spec(
        "prediction", doc="'prediction' (default): keep the upper prediction bound (at "
        "level) under the limit; 'none': the prediction itself.",
        choices=("none", "prediction"),
    )
    level: float = spec(0.95, doc="Level of the prediction bound.", range=(0.5, 0.9999))
    interval: str = spec(
        "auto", doc="Prediction interval of the robust rules (the travel bound, the gain "
        "over the baseline): 'observation' (prediction +- t s), 'conformal' (the fits' "
        "cross-conformal CV+ interval), 'auto' (conformal where the fits hold it, else "
        "observation).", choices=INTERVAL_CHOICES,
    )
    margin_m: float = spec(0.0, doc="Extra constant safety margin.", range=(0.0, None))
    margin_points: int = spec(
        65, doc="Points over the damper range at which the prediction bound is sampled.",
        range=(2, 100000),
    )
    p_cross_min: float = spec(
        0.95, doc="With outcome classifiers in the fits: least admissible probability that "
        "the vehicle crosses.", range=(0.0, 1.0),
    )
    p_tip_max: float = spec(
        0.2, doc="With outcome classifiers in the fits: largest admissible probability that "
        "the vehicle tips over (Table 1's trials tip over in 40-68 % of the trials of a "
        "height, so a tighter bound leaves most cells at the fallback).", range=(0.0, 1.0),
    )
    improvement_level: float = spec(
        0.95, doc="With torque policies: a cell leaves the baseline (maximum damping, "
        "hold-speed) only where its optimum's predicted gain on the scalarised objective "
        "exceeds the one-sided bound, at this level, of the prediction error of that gain; "
        "0.5 takes every predicted gain.", range=(0.5, 0.9999),
    )
    p_grip_saturated_max: float = spec(
        0.2, doc="With grip classifiers in the fits: largest admissible probability that a "
        "wheel's friction saturates on the obstacle (slip velocity at the friction law's "
        "dynamic transition velocity, the tyre sliding at mu_d N: the paper's 'tyre rips'); "
        "a constant torque is admissible up to the largest torque keeping it there. 0.2 as "
        "p_tip_max: saturation unlikely (one in five), not merely less likely than not.",
        range=(0.0, 1.0),
    )
    grip_axles: tuple[str, ...] = spec(
        ("rear",), doc="Axles whose grip bounds the torque (empty: none). The rear by "
        "default: the constant torque acts from t1, so the front wheel's slip on the "
        "obstacle is its impact's, the same at every torque; the rear wheel, driven up to "
        "the obstacle, slips more the higher the torque.", choices=("front", "rear"),
    )


@typed
@dataclass(frozen=True)
class MethodConfig:
    """How one point of each cell's Pareto set is chosen."""

    name: str = spec("weighted_sum", doc="Scalarisation or chooser.", choices=METHODS)
    weights: tuple[float, ...] = spec(
        (1.0, 1.0, 1.0), doc="Weights of (dEc, |pitch|, CDWO), >= 0, not all zero.",
        range=(0.0, None),
    )
    reference: tuple[float, ...] = spec(
        (0.0, 0.0, 0.0), doc="ASF reference point in normalised objectives (0 = ideal).",
    )
    rho: float = spec(1e-4, doc="Augmentation of the achievement function.", range=(0.0, 1.0))
    normalise: str = spec(
        "cell", doc="Objective ranges used to normalise: per cell or over the whole table.",
        choices=("cell", "table"),
    )
    order: tuple[str, ...] = spec(
        OBJECTIVES, doc="Lexicographic priority order.", choices=OBJECTIVES
    )
    slack: float = spec(
        0.05, doc="Lexicographic slack: fraction of an objective's range given up for the next.",
        range=(0.0, 1.0),
    )
    primary: str = spec("delta_ec_j", doc="Objective minimised by the epsilon method.",
                        choices=OBJECTIVES)
    epsilon: tuple[float, ...] = spec(
        (1.0, 1.0), doc="Epsilon method: normalised upper bounds of the other two objectives.",
        range=(0.0, 1.0),
    )
    epsilon_points: int = spec(
        7, doc="Points per objective of the epsilon-constraint grid (Pareto sets, knee).",
        range=(2, 101),
    )

    def __post_init__(self):
        if len(self.weights) != 3:
            raise InputError(f"method.weights needs 3 values (dEc, |pitch|, CDWO), "
                             f"got {len(self.weights)}")
        if not any(w > 0 for w in self.weights):
            raise InputError("method.weights must have at least one positive value, got "
                             f"{list(self.weights)}")
        if len(self.reference) != 3:
            raise InputError(f"method.reference needs 3 values, got {len(self.reference)}")
        if sorted(self.order) != sorted(OBJECTIVES):
            raise InputError(f"method.order must list each of {', '.join(OBJECTIVES)} once, "
                             f"got {list(self.order)}")
        if len(self.epsilon) != 2:
            raise InputError(f"method.epsilon needs 2 values, got {len(self.epsilon)}")


@typed
@dataclass(frozen=True)
class SmoothConfig:
    """Rate limits between neighbouring breakpoints, solved jointly over the grid."""

    enabled: bool = spec(False, doc="Smooth the table.")
    cav_step_vc_ns_mm: float | None = spec(
        None, doc="Largest c_AV change between neighbouring vc breakpoints.", range=(0.0, None)
    )
    cav_step_ho_ns_mm: float | None = spec(
        None, doc="Largest c_AV change between neighbouring hO breakpoints.", range=(0.0, None)
    )
    tau_step_vc_nm: float | None = spec(
        None, doc="Largest τ change between neighbouring vc breakpoints.", range=(0.0, None)
    )
    tau_step_ho_nm: float | None = spec(
        None, doc="Largest τ change between neighbouring hO breakpoints.", range=(0.0, None)
    )


@typed
@dataclass(frozen=True)
class SolverConfig:
    """Per-cell solver."""

    cell_solver: str = spec(
        "exact",
        doc="'exact': certified candidate enumeration in every cell; 'conic': cells whose "
        "scalarised objective is proven convex go through a DPP cvxpy problem (Clarabel).",
        choices=("exact", "conic"),
    )
    feasibility_tol: float = spec(
        1e-10, doc="Relative tolerance of constraint checks.", range=(0.0, 1e-3)
    )


@typed
@dataclass(frozen=True)
class FallbackConfig:
    """What an infeasible cell, and a non-finite lookup input, get."""

    cav: str = spec(
        "max_damping",
        doc="Infeasible cell: 'max_damping' (the paper's setting before crossing) or "
        "'least_travel' (the damping that minimises the predicted wheel travel).",
        choices=("max_damping", "least_travel"),
    )
    nonfinite_tau_nm: float = spec(
        0.0, doc="Torque a lookup returns for a non-finite input (no crossing torque).",
        range=(0.0, None),
    )


@typed
@dataclass(frozen=True)
class OptimiseConfig(ConfigMapping):
    """Everything that defines a table besides the fits."""

    grid: GridConfig = field(default_factory=GridConfig)
    damper: DamperConfig = field(default_factory=DamperConfig)
    torque: TorqueConfig = field(default_factory=TorqueConfig)
    constraint: ConstraintConfig = field(default_factory=ConstraintConfig)
    method: MethodConfig = field(default_factory=MethodConfig)
    smooth: SmoothConfig = field(default_factory=SmoothConfig)
    solver: SolverConfig = field(default_factory=SolverConfig)
    fallback: FallbackConfig = field(default_factory=FallbackConfig)
    allow_extrapolation: bool = spec(
        False, doc="Allow breakpoints and the damper range outside the fits' design box."
    )

    def digest(self) -> str:
        """Stable SHA-256 of the resolved config."""
        def clean(v):
            if isinstance(v, float) and math.isfinite(v) and v == int(v):
                return float(v)
            return v

        blob = json.dumps(self.to_dict(), sort_keys=True, separators=(",", ":"), default=clean)
        return hashlib.sha256(blob.encode()).hexdigest()

    def table_limits(self) -> dict:
        """The damper and τ ranges of a table optimised with this config (its ``meta["limits"]``).

        Examples
        --------
        >>> OptimiseConfig().table_limits()
        {'cav_ns_mm': [0.4, 6.4], 'tau_nm': [0.0, 1.2]}
        """
        cfg = self.to_dict()
        lim = table_limits({"config": {"damper": cfg["damper"], "torque": cfg["torque"]}})
        return {k: [float(x) for x in v] for k, v in lim.items()}


def load_optimise_config(path: str | Path | None = None) -> OptimiseConfig:
    """Load an :class:`OptimiseConfig` from TOML (``None``: the defaults).

    Examples
    --------
    >>> from surrogate import load_optimise_config
    >>> cfg = load_optimise_config()
    >>> len(cfg.grid.vc_m_s), len(cfg.grid.ho_pct_wr)
    (25, 16)
    """
    if path is None:
        return OptimiseConfig()
    return OptimiseConfig.from_dict(read_toml(path), source=str(path))
