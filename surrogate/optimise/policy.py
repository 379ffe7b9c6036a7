"""Tables of a torque policy per cell, from torque-aware fits and outcome classifiers.

When the fits hold every metric both as a hold-speed model (vc, c_AV) and as
a constant-torque model ``<metric>@tau`` (vc, c_AV, τ), and classifiers of
``crossed`` and ``tipped_over`` for both policies (see
:mod:`surrogate.surfaces.outcomes`), each cell chooses between two policies:

- ``"constant"``: a constant wheel torque τ from t1 to t2, τ searched over
  ``[max(0, τ_data_min), min(motor limit, τ_data_max)]`` (the quasi-static
  bounds of :func:`~surrogate.optimise.problem.torque_bounds` are reported,
  not imposed: the crossing classifier says where the vehicle climbs);
- ``"hold-speed"``: the paper's protocol, the drive holds the speed.

A point is admissible when the wheel travel (its upper prediction bound with
the default ``constraint.margin = "prediction"``) is under the limit,
``P(cross) >= p_cross_min`` and ``P(tip) <= p_tip_max``. When the fits hold
the grip classifiers of the axles of ``constraint.grip_axles`` (default the
rear), a constant torque is admissible only up to τ_grip(vc, c_AV), the
largest torque of the searched range up to which ``P(saturated) <=
p_grip_saturated_max`` (``surrogate.optimise.problem.grip_torque_limit``):
the paper's "not so strong as to cause the tyre to rip on the obstacle".
The cell's ``tau_max_nm`` is then the smaller of τ_grip at its c_AV and the
quasi-static bound, and ``binding`` says ``grip`` where the chosen torque is
at τ_grip or the point the cell would take without the grip bound is a
constant torque it excludes (the reason says so where the bound leaves the
cell nothing admissible); fits without them (older fits, data without the grip columns)
change nothing. The objectives (ΔEc, ``|pitch rate at t2|``, ``-CDWO``) are normalised by
their range over the admissible points of *both* policies of the cell and scalarised
(weighted sum or achievement function); the cell takes the best point of either policy, a
tie going to hold-speed. The search is a dense grid (``n_cav`` x ``n_tau`` points;
hold-speed ``n_cav``), evaluated exactly on the surrogates.

The table must not do worse than the vehicle without it. The baseline is the
paper's setting before a crossing: maximum damping, hold-speed. Where the
baseline is admissible, a cell takes its optimum only if the optimum's
predicted gain over the baseline on the scalarised objective exceeds the
one-sided bound (``constraint.improvement_level``, default 95 %) of the
prediction error of that gain: the objectives' prediction intervals
(normalised like the objectives, errors taken as independent); otherwise it keeps the
baseline (``binding`` says ``baseline``). Both robust rules, the travel bound and the
gain, use the interval of ``constraint.interval`` (``"auto"``: the fits' conformal
interval where they hold it, else the observation interval; ``meta["interval_kind"]``
says which). The per-cell normalisation (lo, hi of each objective) goes into
``meta["normalisation"]``, so that a closed-loop score uses the table's own. When the
fits hold the landing pitch, the table reports the predicted ``landing_pitch_deg`` of
each cell's choice: the pitch at a landing on the wheels (the surfaces are fitted on
those), not a prediction that the vehicle lands on them (that is ``1 - p_tip`` and the
crossing probability).

A cell with no admissible point (or a speed no crossing trial of its height
reached) gets the fallback: c_AV of ``fallback.cav``, the hold-speed policy,
τ = ``fallback.nonfinite_tau_nm``, ``feasible = False``, the reason and the score
:data:`~surrogate.crossing_table.FALLBACK_SCORE` (-1, never a chosen point's).

In a feasible hold-speed cell ``tau_nm`` is not applied; it is what the bilinear τ
lookup blends in next to a constant-torque cell (the policy is the nearest
cell's). It holds the τ of the nearest constant-torque cell among its eight
neighbours (nearest in grid steps, then the higher τ): between a
constant-torque cell and a hold-speed cell the τ applied is then the
constant cell's own, not a blend with a torque no cell chose (a lower torque
than the optimum, too little to climb a higher obstacle). Without such a
neighbour it holds the cell's best admissible constant torque, or the
fallback τ.
"""

from __future__ import annotations

import logging
import time

import numpy as np
import pandas as pd

from surrogate.crossing_table import (
    FALLBACK_SCORE,
    POLICY_CODES,
    POLICY_CONSTANT,
    POLICY_HOLD,
    TABLE_COLUMNS,
    UNITS,
    CrossingTable,
    table_meta,
)
from surrogate.errors import InputError
from surrogate.optimise.fits import CDWO, DELTA_EC, DXW, PITCH, TAU, VC
from surrogate.optimise.problem import grip_model, grip_torque_limit, torque_bounds

__all__ = ["POLICY_COLUMNS", "has_policies", "optimise_policy_table", "N_CAV", "N_TAU"]

log = logging.getLogger(__name__)

LANDING = "landing_pitch_deg"
POLICY_COLUMNS = ("torque_policy", "p_cross", "p_tip")
N_CAV = 33
N_TAU = 21
_BASE = (DELTA_EC, PITCH, CDWO, DXW)
BALLISTIC = "pitch_rate_ballistic_rad_s"
_BIND_FRACTION = 0.01


def _tau(m: str) -> str:
    return m + "@tau"


def pitch_metric(fits) -> str:
    """The pitch rate the optimiser minimises: the ballistic phase's own
    (``pitch_rate_ballistic_rad_s``) when the fits have it for both policies,
    else the reading at t2."""
    metrics = set(getattr(fits, "metrics", ()))
    return BALLISTIC if BALLISTIC in metrics and _tau(BALLISTIC) in metrics else PITCH


def has_policies(fits) -> bool:
    """Whether ``fits`` support a per-cell policy (torque-aware models and classifiers)."""
    metrics = set(getattr(fits, "metrics", ()))
    if not all(m in metrics and _tau(m) in metrics for m in _BASE):
        return False
    has = getattr(fits, "has_outcome", None)
    if has is None:
        return False
    return all(has(o, p) for o in ("crossed", "tipped_over")
               for p in (POLICY_CONSTANT, POLICY_HOLD))


def _evaluate(fits, ho, X, policy, cfg, limit, landing, kind="observation"):
    suffix = "@tau" if policy == POLICY_CONSTANT else ""
    pm = pitch_metric(fits)
    out = {m: np.asarray(fits.predict(m + suffix, ho, X), float)
           for m in dict.fromkeys((*_BASE, pm))}
    c = cfg.constraint
    hi = out[DXW]
    if c.margin == "prediction":
        _, hi = fits.predict_interval(DXW + suffix, ho, X, level=c.level, kind=kind)
        hi = np.asarray(hi, float)
    out["dxw_bound"] = hi + c.margin_m
    # the classifiers see the commanded torque; the surfaces the applied mean torque
    out["p_cross"] = fits.probability("crossed", policy, ho, X)
    out["p_tip"] = fits.probability("tipped_over", policy, ho, X)
    if landing:
        out[LANDING] = np.asarray(fits.predict(LANDING + suffix, ho, X), float)
    F = np.stack([out[DELTA_EC], np.abs(out[pm]), -out[CDWO]], axis=-1)
    ok = ((out["dxw_bound"] <= limit) & (out["p_cross"] >= c.p_cross_min)
          & (out["p_tip"] <= c.p_tip_max))
    return out, F, ok


def _scalarise(Fn, cfg):
    m = cfg.method
    w = np.asarray(m.weights, float)
    if m.name == "weighted_sum":
        return Fn @ w
    r = np.asarray(m.reference, float)
    d = w * (Fn - r)
    return d.max(axis=-1) + m.rho * d.sum(axis=-1)


def _half_widths(fits, ho, X, policy, level, kind="observation"):
    """Half-widths (n, 3) of the objectives' two-sided intervals of ``kind`` at
    ``level`` (ΔEc, pitch rate, CDWO: the same for |pitch| and -CDWO)."""
    suffix = "@tau" if policy == POLICY_CONSTANT else ""
    out = []
    for m in (DELTA_EC, pitch_metric(fits), CDWO):
        lo, hi = fits.predict_interval(m + suffix, ho, X, level=level, kind=kind)
        out.append(0.5 * (np.asarray(hi, float) - np.asarray(lo, float)))
    return np.stack(out, axis=-1)


def _significant_gain(fits, ho, x_opt, pol, x_base, f_opt, f_base, lo, span, cfg, kind):
    """Whether the optimum's predicted gain over the baseline exceeds the one-sided
    ``improvement_level`` bound of its prediction error, and the baseline's score."""
    from scipy.stats import norm

    level = float(cfg.constraint.improvement_level)
    g_opt = _scalarise((f_opt[None, :] - lo) / span, cfg)[0]
    g_base = _scalarise((f_base[None, :] - lo) / span, cfg)[0]
    gain = float(g_base - g_opt)
    if level <= 0.5:
        return gain > 0.0, float(g_base)
    # sigma of each objective from its 95 % interval, normalised like the objective
    z95 = norm.ppf(0.975)
    s_opt = _half_widths(fits, ho, x_opt[None, :], pol, 0.95, kind)[0] / z95 / span
    s_base = _half_widths(fits, ho, x_base[None, :], POLICY_HOLD, 0.95, kind)[0] / z95 / span
    w = np.asarray(cfg.method.weights, float)
    sd = float(np.sqrt(np.sum(w**2 * (s_opt**2 + s_base**2))))
    return gain > float(norm.ppf(level) * sd), float(g_base)


def _binding(out, k, cfg, limit):
    c = cfg.constraint
    names = []
    if out["dxw_bound"][k] >= limit * (1 - 2 * _BIND_FRACTION):
        names.append("dxw")
    if out["p_cross"][k] <= c.p_cross_min + _BIND_FRACTION:
        names.append("p_cross")
    if out["p_tip"][k] >= c.p_tip_max - _BIND_FRACTION:
        names.append("p_tip")
    return names


def _fill_hold_tau(rows, vc, ho):
    """Give each feasible hold-speed cell the τ of its nearest constant-torque neighbour
    (fallback cells keep the documented fallback τ)."""
    at = {(r["vc_m_s"], r["ho_m"]): r for r in rows}
    for r in rows:
        if r["torque_policy"] != POLICY_HOLD or not r["feasible"]:
            continue
        i, j = vc.index(r["vc_m_s"]), ho.index(r["ho_m"])
        best = None
        for di in (-1, 0, 1):
            for dj in (-1, 0, 1):
                if (di or dj) and 0 <= i + di < len(vc) and 0 <= j + dj < len(ho):
                    n = at[(vc[i + di], ho[j + dj])]
                    if n["torque_policy"] == POLICY_CONSTANT:
                        key = (abs(di) + abs(dj), -n["tau_nm"])
                        if best is None or key < best[0]:
                            best = (key, n["tau_nm"])
        if best is not None:
            r["tau_nm"] = float(best[1])


def _admissible(Fc, okc, sc, Fh, okh, sh, cfg):
    """The best admissible point of each policy of one cell and the cell's objective ranges.

    Returns ``(candidates, lo, span)``: ``(value, policy, index)`` per policy
    with an admissible point (hold-speed first), and the low end and width of
    each objective over the admissible points of both policies (over every
    point of the cell where none is admissible).
    """
    fc, fh = Fc[sc][okc[sc]], Fh[sh][okh[sh]]
    if not (fc.size or fh.size):
        allF = np.concatenate([Fc[sc], Fh[sh]])
        lo = allF.min(axis=0)
        r_ = allF.max(axis=0) - lo
        return [], lo, np.where(r_ > 1e-12 * np.maximum(1, np.abs(lo)), r_, 1.0)
    allF = np.concatenate([fc, fh])
    lo, hi = allF.min(axis=0), allF.max(axis=0)
    span = np.where(hi - lo > 1e-12 * np.maximum(1, np.abs(hi)), hi - lo, 1.0)
    cand = []
    for pol, F, ok, s in ((POLICY_HOLD, Fh, okh, sh), (POLICY_CONSTANT, Fc, okc, sc)):
        idx = np.nonzero(ok[s])[0]
        if idx.size:
            val = _scalarise((F[s][idx] - lo) / span, cfg)
            k = int(idx[int(np.argmin(val))])
            cand.append((float(val.min()), pol, s.start + k))
    return cand, lo, span


class _PolicyCells:
    """The search grid of a policy table and the choice of each of its cells."""

    def __init__(self, fits, cfg, setup):
        self.fits, self.cfg = fits, cfg
        self.limit, self.kind = setup.dxw_limit, setup.interval_kind
        self.landing = LANDING in fits.metrics and _tau(LANDING) in fits.metrics
        box = dict(fits.design_box).get(TAU, (0.0, cfg.torque.motor_limit_nm))
        self.tau_lo = max(0.0, float(box[0]))
        self.tau_hi = min(float(cfg.torque.motor_limit_nm), float(box[1]))
        if not self.tau_hi > self.tau_lo:
            raise InputError(f"the torque range searched [{self.tau_lo:g}, {self.tau_hi:g}] N m "
                             "is empty: the fits' torque range and torque.motor_limit_nm do "
                             "not overlap")
        self.cav = cav = np.linspace(setup.cav[0], setup.cav[1], N_CAV)
        tau = np.linspace(self.tau_lo, self.tau_hi, N_TAU)
        self.grip = grip_model(fits, cfg.constraint)
        A, T = np.meshgrid(cav, tau, indexing="ij")
        A, T = A.ravel(), T.ravel()
        self.n_c, self.n_h = A.size, cav.size
        vc = cfg.grid.vc
        # every (vc, point): rows vc-major
        self.Xc = np.column_stack([np.repeat(vc, self.n_c), np.tile(A, vc.size),
                                   np.tile(T, vc.size)])
        self.Xh = np.column_stack([np.repeat(vc, self.n_h), np.tile(cav, vc.size)])
        self.fb_tau = float(cfg.fallback.nonfinite_tau_nm)
        self.box_at = getattr(fits, "data_box_at", None)

    def height(self, h: float) -> dict:
        """Every point of every cell at height ``h``, evaluated for both policies."""
        cfg = self.cfg
        oc, Fc, okc = _evaluate(self.fits, h, self.Xc, POLICY_CONSTANT, cfg, self.limit,
                                self.landing, self.kind)
        oh, Fh, okh = _evaluate(self.fits, h, self.Xh, POLICY_HOLD, cfg, self.limit,
                                self.landing, self.kind)
        dbox = self.box_at(h) if self.box_at else {}
        okc_ungripped, tau_grip = okc, None
        if self.grip is not None:
            vc = cfg.grid.vc
            tau_grip = grip_torque_limit(
                lambda X: self.grip(h, X), np.repeat(vc, self.cav.size),
                np.tile(self.cav, vc.size), self.tau_lo, self.tau_hi,
                cfg.constraint.p_grip_saturated_max).reshape(vc.size, self.cav.size)
            tol = 1e-9 * max(1.0, self.tau_hi)
            limit = np.repeat(np.where(np.isnan(tau_grip), -np.inf, tau_grip).ravel(), N_TAU)
            okc = okc & (self.Xc[:, 2] <= limit + tol)
        return {"h": h, "tb": torque_bounds(h, cfg.torque, cfg.grid.wheel_radius_m),
                "oc": oc, "Fc": Fc, "okc": okc, "oh": oh, "Fh": Fh, "okh": okh,
                "vc_box": dbox.get(VC, (-np.inf, np.inf)), "tau_grip": tau_grip,
                "okc_ungripped": okc_ungripped}

    def _reasons(self, cand, v, vc_box, grip_excluded=False) -> list[str]:
        """Why a cell gets the fallback: nothing admissible, or a speed outside its trials."""
        c, cav = self.cfg.constraint, self.cfg.fallback.cav
        reasons = []
        if not cand and grip_excluded:
            reasons.append("no admissible setting: the grip bound P(saturated) <= "
                           f"{c.p_grip_saturated_max:g} excludes every constant torque that "
                           "meets the other constraints, and no hold-speed setting meets "
                           f"them; fallback c_AV ({cav}), hold-speed")
        elif not cand:
            grip = (f", P(grip saturated) <= {c.p_grip_saturated_max:g}"
                    if self.grip is not None else "")
            reasons.append("no admissible setting: the wheel travel bound, "
                           f"P(cross) >= {c.p_cross_min:g}{grip} or P(tip) <= "
                           f"{c.p_tip_max:g} fails over the whole damper and "
                           f"torque range of both policies; fallback c_AV ({cav}), hold-speed")
        vlo, vhi = vc_box
        if not (vlo - 1e-9 <= v <= vhi + 1e-9) and not self.cfg.allow_extrapolation:
            reasons.append(f"extrapolated: the crossing trials at this height span vc "
                           f"{vlo:g}-{vhi:g} m/s; fallback c_AV ({cav}), hold-speed")
        return reasons

    def _guard(self, e, best, kb, lo, span):
        """``best``, or the baseline ``kb`` where the gain over it is not significant."""
        _, pol_b, k_b = best
        X_b, F_b = (self.Xc, e["Fc"]) if pol_b == POLICY_CONSTANT else (self.Xh, e["Fh"])
        sig, base_val = _significant_gain(self.fits, e["h"], X_b[k_b], pol_b, self.Xh[kb], F_b[k_b],
                                          e["Fh"][kb], lo, span, self.cfg, self.kind)
        return (best, False) if sig else ((base_val, POLICY_HOLD, kb), True)

    def cell(self, e: dict, i: int, v: float):
        """The row of cell ``(vc[i], h)``, its normalisation and whether it kept the baseline."""
        n_c, n_h, oh = self.n_c, self.n_h, e["oh"]
        sc, sh = slice(i * n_c, (i + 1) * n_c), slice(i * n_h, (i + 1) * n_h)
        cand, lo, span = _admissible(e["Fc"], e["okc"], sc, e["Fh"], e["okh"], sh, self.cfg)
        free = None  # the best point without the grip bound, where it excluded it
        if e["tau_grip"] is not None:
            c0 = _admissible(e["Fc"], e["okc_ungripped"], sc, e["Fh"], e["okh"], sh,
                             self.cfg)[0]
            b0 = min(c0, key=lambda c: c[0]) if c0 else None
            free = b0 if b0 is not None and not e["okc"][b0[2]] and b0[1] == POLICY_CONSTANT \
                else None
        reasons = self._reasons(cand, v, e["vc_box"], free is not None)
        best = min(cand, key=lambda c: c[0]) if cand else None  # a tie: hold-speed first
        const = [c for c in cand if c[1] == POLICY_CONSTANT]
        kb = sh.start + n_h - 1  # the baseline: the highest damping, hold-speed
        guarded = False
        if not reasons and e["okh"][kb] and not (best[1] == POLICY_HOLD and best[2] == kb):
            best, guarded = self._guard(e, best, kb, lo, span)
        if reasons:
            pol = POLICY_HOLD
            if self.cfg.fallback.cav == "least_travel":
                k = sh.start + int(np.argmin(oh["dxw_bound"][sh]))
            else:
                k = sh.start + n_h - 1  # the highest damping
            out, value, t_nm, binding = oh, FALLBACK_SCORE, self.fb_tau, []
        else:
            value, pol, k = best
            out = e["oc"] if pol == POLICY_CONSTANT else oh
            t_nm = float(self.Xc[const[0][2], 2]) if const else self.fb_tau
            binding = _binding(out, k, self.cfg, self.limit) + (["baseline"] if guarded else [])
        X = self.Xc if pol == POLICY_CONSTANT and not reasons else self.Xh
        tau_max = e["tb"].tau_max_nm
        if e["tau_grip"] is not None:
            tau_max, grip_binds = self._grip_at(e, i, float(X[k, 1]), pol, X[k])
            binding += ["grip"] if (grip_binds or free is not None) and not reasons else []
        row = _row(out, k, e, v, float(X[k, 1]), t_nm, pol, value, reasons, binding,
                   self.limit, self.landing)
        row["tau_max_nm"] = float(tau_max)
        return row, ((float(v), e["h"]), lo, lo + span), guarded

    def _grip_at(self, e, i, cav, pol, x):
        """τ_max of cell ``i`` at its chosen c_AV (the smaller of the motor's and the
        grip's; the lowest torque searched where no torque keeps grip) and whether the
        chosen constant torque is at the grip's limit."""
        j = int(np.argmin(np.abs(self.cav - cav)))
        g = float(e["tau_grip"][i, j])
        tau_max = min(e["tb"].tau_max_nm, self.tau_lo if np.isnan(g) else g)
        step = _BIND_FRACTION * (self.tau_hi - self.tau_lo)
        return tau_max, bool(pol == POLICY_CONSTANT and g < self.tau_hi and x[2] >= g - step)


def _row(out, k, e, v, c_ns, t_nm, pol, value, reasons, binding, limit, landing) -> dict:
    """The table row of one cell from the predictions ``out`` at its chosen point ``k``."""
    tb = e["tb"]
    row = {
        "vc_m_s": float(v), "ho_m": e["h"], "cav_ns_mm": c_ns, "tau_nm": t_nm,
        "feasible": not reasons, "binding": ";".join(binding) or "none",
        "reason": "; ".join(reasons), "tau_source": "optimised",
        "tau_min_nm": tb.tau_min_nm, "tau_max_nm": tb.tau_max_nm,
        "delta_ec_j": float(out[DELTA_EC][k]),
        "pitch_rate_t2_rad_s": float(out[PITCH][k]),
        "cdwo_s": float(out[CDWO][k]), "dxw_max_m": float(out[DXW][k]),
        "dxw_margin_m": float(out["dxw_bound"][k] - out[DXW][k]),
        "dxw_limit_m": limit, "score": float(value),
        "torque_policy": pol, "p_cross": float(out["p_cross"][k]),
        "p_tip": float(out["p_tip"][k]),
    }
    if BALLISTIC in out:
        row[BALLISTIC] = float(out[BALLISTIC][k])
    if landing:
        row[LANDING] = float(out[LANDING][k])
    return row


def _normalisation(frame, norms, pitch: str = PITCH) -> dict:
    """The per-cell objective ranges, in the frame's row order."""
    order = {key: i for i, (key, _, _) in enumerate(norms)}
    keys = list(zip(frame["vc_m_s"].astype(float), frame["ho_m"].astype(float), strict=True))
    return {
        "lo": [[float(x) for x in norms[order[k]][1]] for k in keys],
        "hi": [[float(x) for x in norms[order[k]][2]] for k in keys],
        "objectives": ["delta_ec_j", f"abs_{pitch}", "neg_cdwo_s"],
        "source": "per cell: the range of each objective over the cell's admissible points "
                  "of both policies (every point where none is admissible)",
    }


def _grip_meta(cfg, grid: _PolicyCells) -> dict:
    """The grip constraint's entry of the metadata (none without grip classifiers)."""
    if grid.grip is None:
        return {}
    return {"grip": {
        "axles": list(cfg.constraint.grip_axles),
        "p_saturated_max": float(cfg.constraint.p_grip_saturated_max),
        "rule": "a constant torque is admissible up to the largest torque of the searched "
                "range up to which P(saturated) of every named axle stays at or below "
                "p_saturated_max; tau_max_nm is the smaller of that (at the cell's c_AV) "
                "and the quasi-static bound",
    }}


def _policy_meta(fits, cfg, grid: _PolicyCells, frame, counts, n_guarded, elapsed) -> dict:
    """The metadata of a table of a torque policy per cell."""
    units = dict(UNITS, p_cross="1", p_tip="1", torque_policy="-")
    if grid.landing:
        units[LANDING] = "deg"
    if pitch_metric(fits) == BALLISTIC:
        units[BALLISTIC] = "rad/s"
    meta = table_meta(fits_sha256=str(fits.digest()), config=cfg.to_dict(),
                      config_sha256=cfg.digest(), limits=cfg.table_limits(),
                      method=cfg.method.name, pitch_model=_tau(pitch_metric(fits)),
                      tau_source="optimised")
    meta.update({
        "tau_rule": None,
        "torque_policy": {
            "column": "torque_policy", "values": [POLICY_CONSTANT, POLICY_HOLD],
            "codes": dict(POLICY_CODES),
            "search": {"n_cav": N_CAV, "n_tau": N_TAU, "tau_nm": [grid.tau_lo, grid.tau_hi]},
            "p_cross_min": cfg.constraint.p_cross_min, "p_tip_max": cfg.constraint.p_tip_max,
            "counts": {str(k): int(v) for k, v in counts.items()},
            "baseline_kept": n_guarded,
            "improvement_level": float(cfg.constraint.improvement_level),
            **_grip_meta(cfg, grid),
        },
        "fallback": {
            "cav_ns_mm": float(cfg.damper.cav_max_ns_mm), "tau_nm": grid.fb_tau,
            "infeasible_cell_cav": cfg.fallback.cav, "torque_policy": POLICY_HOLD,
        },
        "units": units, "n_cells": len(frame), "n_infeasible": int((~frame["feasible"]).sum()),
        "n_cells_conic": 0, "elapsed_s": elapsed, "smoothing": None, "interval_kind": grid.kind,
    })
    return meta


def optimise_policy_table(fits, cfg, setup):
    """The table of c_AV and torque policy per cell (see the module docstring).

    ``setup`` is the resolved :class:`surrogate.optimise.table._Setup`.
    """
    t0 = time.perf_counter()
    if cfg.method.name not in ("weighted_sum", "asf"):
        raise InputError(f"method.name = {cfg.method.name!r} is not available with torque "
                         "policies; use 'weighted_sum' or 'asf'")
    if cfg.smooth.enabled:
        raise InputError("smooth.enabled = true is not available with torque policies "
                         "(the policy is discrete); set smooth.enabled = false")
    vc, ho = cfg.grid.vc, cfg.grid.ho
    setup.check_grid(vc, ho)
    grid = _PolicyCells(fits, cfg, setup)
    rows, norms, n_guarded = [], [], 0
    for h in ho:
        e = grid.height(float(h))
        for i, v in enumerate(vc):
            row, norm, guarded = grid.cell(e, i, v)
            rows.append(row)
            norms.append(norm)
            n_guarded += guarded
    cols = (list(TABLE_COLUMNS) + list(POLICY_COLUMNS) + ([LANDING] if grid.landing else [])
            + ([BALLISTIC] if pitch_metric(fits) == BALLISTIC else []))
    _fill_hold_tau(rows, list(map(float, vc)), list(map(float, ho)))
    frame = pd.DataFrame(rows, columns=cols)
    frame = frame.sort_values(["vc_m_s", "ho_m"], kind="stable").reset_index(drop=True)
    if not np.all(np.isfinite(frame.select_dtypes("number").to_numpy())):
        raise RuntimeError("table holds a non-finite value")  # a bug, never a user error
    elapsed = time.perf_counter() - t0
    counts = frame.loc[frame.feasible, "torque_policy"].value_counts().to_dict()
    meta = _policy_meta(fits, cfg, grid, frame, counts, n_guarded, elapsed)
    meta["normalisation"] = _normalisation(frame, norms, pitch_metric(fits))
    log.info("optimised %d cells with torque policies in %.3f s (%d infeasible; %s)",
             len(frame), elapsed, meta["n_infeasible"], counts)
    return CrossingTable(frame, vc.copy(), ho.copy(), meta)
