"""Optimal lookup tables of c_AV and τ over vc x hO.

With torque-aware fits and outcome classifiers the table holds a torque
policy per cell (column ``torque_policy``: ``"constant"`` or
``"hold-speed"``; see :mod:`surrogate.optimise.policy`). Without a torque
factor in the fits (a DoE without a torque campaign) no τ is chosen: every
cell holds the hold-speed policy (the drive holds the speed; ``tau_source``
``"hold-speed"``, ``tau_nm`` the fallback's torque, applied nowhere), and
``meta["hold_speed"]`` says so; the quasi-static τ bounds are reported, not
imposed.

:func:`optimise_table` builds every cell's :class:`~surrogate.optimise.problem.CellProblem`
from the fits, solves it with the configured method and assembles a
:class:`~surrogate.crossing_table.CrossingTable`: one row per cell with the chosen c_AV and τ, the
predicted metrics, feasibility and the binding constraints. It never holds
NaN: an infeasible cell gets the documented fallback and ``feasible =
False`` with a reason. The ``score`` of a cell whose point is the fallback
(nothing feasible, or the surfaces would extrapolate) is
:data:`~surrogate.crossing_table.FALLBACK_SCORE`, -1: never the score of a chosen point, which is a
weighted sum (or, for ``asf``, an achievement value) of objectives
normalised to [0, 1], so at least 0 with the default reference point.
"""

from __future__ import annotations

import logging
import math
import time

import numpy as np
import pandas as pd

from surrogate.crossing_table import (
    FALLBACK_SCORE,
    POLICY_HOLD,
    TABLE_COLUMNS,
    UNITS,
    CrossingTable,
    table_meta,
)
from surrogate.errors import InputError
from surrogate.optimise import global_ as gl
from surrogate.optimise.config import OBJECTIVES, OptimiseConfig
from surrogate.optimise.fits import (
    CAV,
    CDWO,
    DELTA_EC,
    DXW,
    PITCH_TAU,
    TAU,
    VC,
    check_fits,
)
from surrogate.optimise.methods import (
    AchievementScalarisation,
    CellSolution,
    Normalisation,
    WeightedSum,
    objective_ranges,
    solution_at,
    solve,
)
from surrogate.optimise.pareto import epsilon_choice, epsilon_front, knee_point, lexicographic
from surrogate.optimise.policy import has_policies, optimise_policy_table
from surrogate.optimise.problem import (
    CellProblem,
    collapse,
    grip_model,
    grip_torque_limit,
    limit_by_grip,
    torque_bounds,
)
from surrogate.optimise.smooth import smooth_table
from surrogate.surfaces.interval_kind import resolve_interval_kind

__all__ = ["optimise_table", "cell_problems", "choose"]

log = logging.getLogger(__name__)

#: What a table of fits without a torque factor says about its torque (``meta["hold_speed"]``).
HOLD_SPEED_NOTE = ("no torque factor in the fits (a DoE without a torque campaign): every cell "
                   "holds the hold-speed policy, the drive holds the speed and no tau is "
                   "applied; a torque campaign makes tau a decision")



# -- setting up the cells -------------------------------------------------------
class _Setup:
    """Everything resolved once for a table: fits checks, ranges, torque, margins."""

    def __init__(self, fits, cfg: OptimiseConfig):
        self.fits, self.cfg = fits, cfg
        self.pitch_metric = check_fits(fits)
        self.tau_optimised = self.pitch_metric == PITCH_TAU
        box = dict(fits.design_box)
        lv = np.asarray(fits.ho_levels_m, float)
        self.cav = (cfg.damper.cav_min_ns_mm, cfg.damper.cav_max_ns_mm)
        if not cfg.allow_extrapolation:
            lo, hi = box.get(CAV, self.cav)
            if self.cav[0] < lo - 1e-9 or self.cav[1] > hi + 1e-9:
                raise InputError(
                    f"damper range [{self.cav[0]:g}, {self.cav[1]:g}] Ns/mm must lie within the "
                    f"fits' c_AV range [{lo:g}, {hi:g}]; narrow it or set "
                    "allow_extrapolation = true"
                )
        self.vc_box = box.get(VC)
        self.lv = lv
        self.tau_box = box.get(TAU) if self.tau_optimised else None
        lim = cfg.constraint.dxw_limit_m
        self.dxw_limit = float(fits.dxw_limit_m if lim is None else lim)
        self.interval_kind = resolve_interval_kind(fits, cfg.constraint.interval)
        if self.interval_kind == "conformal":
            from surrogate.surfaces.decision import CONFORMAL_LEVELS

            if not any(abs(cfg.constraint.level - lv) < 1e-12 for lv in CONFORMAL_LEVELS):
                raise InputError(
                    f"constraint.level must be one of "
                    f"{', '.join(f'{lv:g}' for lv in CONFORMAL_LEVELS)} with the conformal "
                    f"interval, got {cfg.constraint.level:g}; pick one or set "
                    "constraint.interval = 'observation'")
        if not math.isfinite(self.dxw_limit) or self.dxw_limit <= 0:
            raise InputError(f"dxw limit must be a positive number of metres, got "
                             f"{self.dxw_limit}; set constraint.dxw_limit_m")

    def check_grid(self, vc, ho):
        tol = 1e-9
        if ho.min() < self.lv[0] - tol or ho.max() > self.lv[-1] + tol:
            raise InputError(
                f"hO breakpoints must lie within the fitted heights [{self.lv[0]:.6g}, "
                f"{self.lv[-1]:.6g}] m, got [{ho.min():.6g}, {ho.max():.6g}]; change "
                "grid.ho_pct_wr or grid.ho_m"
            )
        if self.vc_box is not None and not self.cfg.allow_extrapolation and (
            vc.min() < self.vc_box[0] - tol or vc.max() > self.vc_box[1] + tol
        ):
            raise InputError(
                f"vc breakpoints must lie within the fits' speed range [{self.vc_box[0]:g}, "
                f"{self.vc_box[1]:g}] m/s, got [{vc.min():g}, {vc.max():g}]; change "
                "grid.vc_m_s or set allow_extrapolation = true"
            )

    def margins(self, ho: float, vc: np.ndarray) -> np.ndarray:
        c = self.cfg.constraint
        m = np.full(vc.size, c.margin_m)
        if c.margin == "prediction":
            cav = np.linspace(self.cav[0], self.cav[1], c.margin_points)
            names = tuple(self.fits.variables(DXW))
            V, A = np.meshgrid(vc, cav, indexing="ij")
            cols = {VC: V.ravel(), CAV: A.ravel()}
            X = np.stack([cols[n] for n in names], axis=1)
            pred = np.asarray(self.fits.predict(DXW, ho, X), float)
            low, high = self.fits.predict_interval(DXW, ho, X, level=c.level,
                                                   kind=self.interval_kind)
            # the bound's distance above the prediction; a conformal interval may be of a
            # model other than the prediction's (the decision model's): its own half-width
            high = np.asarray(high, float)
            above = (high - pred if self.interval_kind != "conformal"
                     else 0.5 * (high - np.asarray(low, float)))
            half = above.reshape(vc.size, cav.size)
            if not np.all(np.isfinite(half)):
                raise InputError(f"prediction bound of {DXW!r} at hO = {ho:g} m is not finite")
            m = m + np.maximum(half.max(axis=1), 0.0)
        return m

    def grip_bounds(self, tb, ho: float, vc: float):
        """``tb`` limited by the grip at speed ``vc`` (the lowest τ_grip over the damper
        range, so that any c_AV keeps grip), when τ is optimised and the fits hold the
        grip classifiers."""
        grip = grip_model(self.fits, self.cfg.constraint) if self.tau_optimised else None
        if grip is None:
            return tb
        lo, hi = self.tau_box if self.tau_box is not None else (tb.tau_min_nm, tb.tau_max_nm)
        lo, hi = max(lo, 0.0), max(min(hi, tb.tau_max_nm), max(lo, 0.0))
        cav = np.linspace(self.cav[0], self.cav[1], self.cfg.constraint.margin_points)
        g = grip_torque_limit(lambda X: grip(ho, X), np.full(cav.size, vc), cav, lo, hi,
                              self.cfg.constraint.p_grip_saturated_max)
        return limit_by_grip(tb, float(np.nan if np.isnan(g).any() else g.min()), lo)

    def problems(self, ho: float, vc: np.ndarray) -> list[CellProblem]:
        cfg = self.cfg
        tb = torque_bounds(ho, cfg.torque, cfg.grid.wheel_radius_m)
        ec = collapse(self.fits, DELTA_EC, ho, vc)[:, :, 0]
        cd = collapse(self.fits, CDWO, ho, vc)[:, :, 0]
        dx = collapse(self.fits, DXW, ho, vc)[:, :, 0]
        pr = collapse(self.fits, self.pitch_metric, ho, vc)
        margin = self.margins(ho, vc)
        if not self.tau_optimised:
            # without a torque factor the drive holds the speed: no τ is chosen, the cell
            # holds the torque of no crossing (applied nowhere: its policy is hold-speed)
            fixed = float(cfg.fallback.nonfinite_tau_nm)
        elif tb.feasible:  # a τ range of one point
            fixed = tb.tau_min_nm + cfg.torque.rule_fraction * (tb.tau_max_nm - tb.tau_min_nm)
        else:
            fixed = tb.tau_max_nm
        out = []
        for n, v in enumerate(vc):
            out.append(CellProblem(
                vc_m_s=float(v), ho_m=float(ho), cav_bounds=self.cav,
                tau_bounds=self.grip_bounds(tb, ho, float(v)),
                tau_optimised=self.tau_optimised, tau_fixed_nm=float(fixed),
                ec=ec[n], pitch=pr[n], cdwo=cd[n], dxw=dx[n], dxw_limit_m=self.dxw_limit,
                dxw_margin_m=float(margin[n]), feasibility_tol=cfg.solver.feasibility_tol,
                tau_box=self.tau_box,
            ))
        return out


def cell_problems(fits, config: OptimiseConfig | None = None, vc=None, ho=None):
    """The :class:`CellProblem` of every (vc, hO) cell, as a nested list ``[i_vc][j_ho]``.

    ``vc`` and ``ho`` default to the config's breakpoints.
    """
    cfg = config or OptimiseConfig()
    st = _Setup(fits, cfg)
    vc = cfg.grid.vc if vc is None else np.atleast_1d(np.asarray(vc, float))
    ho = cfg.grid.ho if ho is None else np.atleast_1d(np.asarray(ho, float))
    st.check_grid(vc, ho)
    cols = [st.problems(h, vc) for h in ho]
    return [[cols[j][i] for j in range(ho.size)] for i in range(vc.size)]


def choose(problem: CellProblem, norm: Normalisation, S, cfg: OptimiseConfig
           ) -> CellSolution | None:
    """Solve one cell with the configured method (``None``: nothing feasible)."""
    m = cfg.method
    idx = {name: i for i, name in enumerate(OBJECTIVES)}
    ws = WeightedSum(tuple(m.weights))
    conic = cfg.solver.cell_solver == "conic"
    if m.name == "weighted_sum":
        return solve(problem, ws, norm, S, conic=conic)
    if m.name == "asf":
        return solve(problem, AchievementScalarisation(tuple(m.weights), tuple(m.reference),
                                                       m.rho), norm, S, conic=conic)
    if m.name == "lexicographic":
        sol = lexicographic(problem, norm, [idx[o] for o in m.order], m.slack)
    elif m.name == "epsilon":
        sol = epsilon_choice(problem, norm, idx[m.primary], m.epsilon)
    else:  # knee
        front = epsilon_front(problem, norm, primary=0, points=m.epsilon_points)
        if not front.solutions:
            return None
        sol = front.solutions[knee_point(norm(front.F))]
    if sol is not None:
        sol.value = float(ws(norm(sol.F[None, :]))[0])
    return sol


def _fallback(problem: CellProblem, cfg: OptimiseConfig) -> CellSolution:
    """The documented safe point of a cell where nothing is feasible."""
    sc = problem.scaled()
    full = np.array([[-1.0, 1.0]])
    if cfg.fallback.cav == "least_travel":
        t, _ = gl.minimise_max_1d(sc["g"][None, :], full)
    else:
        t = 1.0
    s = np.nan
    if sc["two_d"]:
        _, s = gl.profile(sc["p2"], np.array([t]))
        s = float(s[0])
    return solution_at(problem, t, s, np.nan)


def _feasible_sets(probs, cells, cfg: OptimiseConfig):
    """Feasible c_AV intervals of every cell and the objective ranges of those with any."""
    S, norms = {}, {}
    for i, j in cells:
        p = probs[j][i]
        S[i, j] = p.feasible_set()
        if S[i, j].size:
            norms[i, j] = objective_ranges(p, S[i, j])
    if cfg.method.normalise == "table" and norms:
        lo = np.min([n.lo for n in norms.values()], axis=0)
        hi = np.max([n.hi for n in norms.values()], axis=0)
        norms = {k: Normalisation(lo, hi) for k in norms}
    return S, norms


def _solve_cell(p: CellProblem, norm, S, cfg: OptimiseConfig, vc_m_s: float, data_box
                ) -> CellSolution:
    """The chosen point of one cell, or its fallback with the reasons."""
    sol = choose(p, norm, S, cfg) if norm is not None else None
    reasons = []
    if sol is None:
        sol = _fallback(p, cfg)
        reasons.append("dxw: predicted wheel travel above the limit over the whole "
                       f"damper range; fallback c_AV ({cfg.fallback.cav})")
    if not p.tau_feasible and p.tau_optimised:  # hold-speed applies no τ: no τ bound
        why = p.tau_bounds.reason or "tau range outside the fits' torque range"
        reasons.append(f"tau: {why}; fallback tau = tau_max")
    lo, hi = data_box.get("vc_m_s", (-np.inf, np.inf))
    if not (lo - 1e-9 <= vc_m_s <= hi + 1e-9) and not cfg.allow_extrapolation:
        # no trial that crossed at this height reached this speed: the surfaces
        # extrapolate, so the cell gets the safe fallback
        if not reasons:
            sol = _fallback(p, cfg)
        reasons.append(f"extrapolated: the crossing trials at this height span vc "
                       f"{lo:g}-{hi:g} m/s; fallback c_AV ({cfg.fallback.cav})")
    sol.feasible = not reasons
    sol.reason = "; ".join(reasons)
    return sol


def _row(p: CellProblem, sol: CellSolution) -> dict:
    """The table row of one cell."""
    tb = p.tau_bounds
    src = "optimised" if p.tau_optimised else POLICY_HOLD
    if not p.tau_feasible and p.tau_optimised:
        src = "fallback"
    return {
        "vc_m_s": float(p.vc_m_s), "ho_m": float(p.ho_m),
        "cav_ns_mm": sol.cav_ns_mm, "tau_nm": sol.tau_nm,
        "feasible": bool(sol.feasible),
        "binding": ";".join(_grip_binding(sol.binding, tb)) if sol.binding else "none",
        "reason": sol.reason or "",
        "tau_source": src, "tau_min_nm": tb.tau_min_nm, "tau_max_nm": tb.tau_max_nm,
        "delta_ec_j": sol.metrics["delta_ec_j"],
        "pitch_rate_t2_rad_s": sol.metrics["pitch_rate_t2_rad_s"],
        "cdwo_s": sol.metrics["cdwo_s"], "dxw_max_m": sol.metrics["dxw_max_m"],
        "dxw_margin_m": p.dxw_margin_m, "dxw_limit_m": p.dxw_limit_m,
        "score": float(sol.value) if np.isfinite(sol.value) else FALLBACK_SCORE,
    }


def _grip_binding(binding, tb) -> list:
    """``tau_max`` reads ``tau_max_grip`` where τ_max is the grip's."""
    return [b + "_grip" if b == "tau_max" and tb.source == "grip" else b for b in binding]


def _meta(fits, cfg: OptimiseConfig, st: _Setup, frame, sols, elapsed, smooth_report) -> dict:
    """The metadata of a table of one τ per cell."""
    meta = table_meta(fits_sha256=str(fits.digest()), config=cfg.to_dict(),
                      config_sha256=cfg.digest(), limits=cfg.table_limits(),
                      method=cfg.method.name, pitch_model=st.pitch_metric,
                      tau_source="optimised" if st.tau_optimised else POLICY_HOLD)
    meta.update({
        "tau_rule": None,
        "hold_speed": None if st.tau_optimised else HOLD_SPEED_NOTE,
        "fallback": {
            "cav_ns_mm": float(cfg.damper.cav_max_ns_mm),
            "tau_nm": float(cfg.fallback.nonfinite_tau_nm),
            "infeasible_cell_cav": cfg.fallback.cav,
            **({} if st.tau_optimised else {"torque_policy": POLICY_HOLD}),
        },
        "units": UNITS,
        "n_cells": len(frame),
        "n_infeasible": int((~frame["feasible"]).sum()),
        "n_cells_conic": sum(1 for s in sols.values() if s.extra.get("solver") == "conic"),
        "elapsed_s": elapsed,
        "smoothing": smooth_report,
        "interval_kind": st.interval_kind,
    })
    return meta


def optimise_table(fits, config: OptimiseConfig | None = None) -> CrossingTable:
    """Optimal c_AV and τ at every (vc, hO) breakpoint.

    Parameters
    ----------
    fits : FitSet-like
        Surrogates following the fit-set contract (see :mod:`surrogate.optimise.fits`).
    config : OptimiseConfig, optional
        Breakpoints, damper range, torque, constraint, method, smoothing.

    Returns
    -------
    CrossingTable

    Examples
    --------
    >>> from surrogate.optimise.fits import demo_fits
    >>> table = optimise_table(demo_fits())
    >>> table.grid("cav_ns_mm").shape
    (25, 16)
    >>> bool(np.isfinite(table.frame.select_dtypes("number")).all().all())
    True
    """
    t0 = time.perf_counter()
    cfg = config or OptimiseConfig()
    st = _Setup(fits, cfg)
    if has_policies(fits):
        return optimise_policy_table(fits, cfg, st)
    vc, ho = cfg.grid.vc, cfg.grid.ho
    st.check_grid(vc, ho)
    probs = [st.problems(h, vc) for h in ho]  # [j_ho][i_vc]
    box_at = getattr(fits, "data_box_at", None)
    data_boxes = [box_at(float(h)) if box_at else {} for h in ho]
    cells = [(i, j) for i in range(vc.size) for j in range(ho.size)]
    S, norms = _feasible_sets(probs, cells, cfg)
    sols = {(i, j): _solve_cell(probs[j][i], norms.get((i, j)), S[i, j], cfg, vc[i],
                                data_boxes[j]) for i, j in cells}
    smooth_report = None
    if cfg.smooth.enabled:
        sols, smooth_report = smooth_table(probs, sols, norms, S, cfg, vc, ho)
    rows = [_row(probs[j][i], sols[i, j]) for i, j in cells]
    frame = pd.DataFrame(rows, columns=list(TABLE_COLUMNS))
    if not st.tau_optimised:  # the policy of every cell, as a policy table states it
        frame["torque_policy"] = POLICY_HOLD
    num = frame.select_dtypes("number").to_numpy()
    if not np.all(np.isfinite(num)):  # a bug, never a user error
        raise RuntimeError("table holds a non-finite value")
    elapsed = time.perf_counter() - t0
    meta = _meta(fits, cfg, st, frame, sols, elapsed, smooth_report)
    log.info("optimised %d cells in %.3f s (%d infeasible)", len(cells), elapsed,
             meta["n_infeasible"])
    if meta["hold_speed"]:
        log.info("%s", meta["hold_speed"])
    return CrossingTable(frame, vc.copy(), ho.copy(), meta)
