"""Sequential design: the next batch of trials, chosen from the closed loop's errors.

A refinement round spends ``budget`` trials where the last closed-loop
verification found the surrogates wrong, without breaking their per-height
structure (every trial lies at a fitted height, or at a new height that gets
a whole level's batch).

The rule, in order:

1. **Residual of a point.** For each verified point ``i`` and metric ``m``,
   ``r_im = |error_m,i| / mean_j |m_j|`` (the error relative to the metric's
   mean absolute simulated value over the points, as the closed loop's
   ``rel_mean_abs``). The point's residual is the *maximum* over the metrics
   (``combine="max"``: a point wrong in any metric counts) or their *sum*
   (``combine="sum"``). A metric a point has no value of counts 0.
2. **Worst band.** The bands are the intervals between consecutive fitted
   heights; a band's score is the mean residual of its points. When the
   worst band is at least ``min_band_m`` wide and the budget holds
   ``new_level_trials``, its midpoint becomes a new fitted height and gets a
   space-filling batch (:func:`level_batch`): a seeded Latin hypercube over
   vc (linear) and c_AV (log scale), split between the hold-speed policy and
   the constant-torque policy (tau over the campaign's range) in the
   proportion ``hold_fraction``.
3. **Points at existing heights.** The rest of the budget goes to candidates
   near the verified points: each point snapped to its nearest fitted height
   (same vc, c_AV, policy and tau), and ``jitter`` seeded neighbours of it in
   the scaled coordinates. A candidate's score is its point's residual times
   the fits' interval width at the candidate (``width``, 1 when not given);
   candidates are taken greedily by score, skipping any closer than
   ``min_distance`` (scaled coordinates: vc and log c_AV and tau mapped to
   [0, 1] over the box; other heights and other policies are never close) to
   a chosen one. When that floor leaves the budget unspent (the candidates
   crowd around few bad spots), the floor is halved and the pass repeated
   over the candidates not taken, down to ``MIN_FLOOR_FRACTION`` of it: the
   budget goes to the worst places first, spread as widely as it allows.

Taking the points of largest error times predictive uncertainty, with a
distance floor so that one bad spot does not take the whole batch, is the
batch form of the uncertainty-sampling rules of active learning for
regression (Sacks et al. 1989, *Design and analysis of computer
experiments*, Stat. Sci. 4(4); Settles 2012, *Active Learning*, ch. 3;
Kirsch et al. 2019, BatchBALD, for the batch's diversity). The result is
deterministic for a seed.

Examples
--------
>>> import numpy as np
>>> from surrogate.doe.sequential import SearchBox, choose_batch
>>> pts = {"ho_m": np.array([0.02, 0.03, 0.05]), "vc_m_s": np.array([4.0, 8.0, 12.0]),
...        "cav_ns_mm": np.array([0.5, 1.0, 4.0]), "tau_nm": np.array([np.nan] * 3)}
>>> batch = choose_batch(pts, np.array([0.1, 0.9, 0.2]), np.array([0.018625, 0.0596]),
...                      budget=12, box=SearchBox(torque=False), new_level_trials=8, seed=0)
>>> len(batch.points), batch.new_level_m
(12, 0.0391125)
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np

from surrogate.checks import height_band
from surrogate.errors import InputError

__all__ = ["SearchBox", "Batch", "point_residuals", "band_scores", "level_batch",
           "snap_to_levels", "choose_batch"]

#: Heights closer than this (m) are one level.
LEVEL_TOL_M = 1e-9


@dataclass(frozen=True)
class SearchBox:
    """The factor ranges of a batch: those of the torque campaign and the paper design.

    Attributes
    ----------
    vc_m_s : (float, float)
        Speed range (m/s), sampled linearly.
    cav_ns_mm : (float, float)
        Damping range (N s/mm), sampled on a log scale.
    tau_nm : (float, float)
        Constant wheel torque range (N m) of the constant-torque policy.
    torque : bool
        Whether the fits have a torque factor (else every trial holds the speed).
    hold_fraction : float
        Share of a new level's batch that holds the speed (the rest: constant tau).
    """

    vc_m_s: tuple[float, float] = (3.0, 15.0)
    cav_ns_mm: tuple[float, float] = (0.4, 6.4)
    tau_nm: tuple[float, float] = (0.0, 1.2)
    torque: bool = True
    hold_fraction: float = 25 / 85

    def scaled(self, vc, cav, tau) -> np.ndarray:
        """Coordinates in [0, 1]: vc, log c_AV and tau (0 for hold-speed)."""
        vc, cav = np.asarray(vc, float), np.asarray(cav, float)
        tau = np.nan_to_num(np.asarray(tau, float), nan=self.tau_nm[0])
        lo, hi = np.log(self.cav_ns_mm)
        return np.column_stack([(vc - self.vc_m_s[0]) / np.ptp(self.vc_m_s),
                                (np.log(cav) - lo) / (hi - lo),
                                (tau - self.tau_nm[0]) / max(np.ptp(self.tau_nm), 1e-12)])

    def unscaled(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """vc, c_AV and tau of scaled coordinates (clipped into the box)."""
        u = np.clip(u, 0.0, 1.0)
        lo, hi = np.log(self.cav_ns_mm)
        return (self.vc_m_s[0] + u[:, 0] * np.ptp(self.vc_m_s), np.exp(lo + u[:, 1] * (hi - lo)),
                self.tau_nm[0] + u[:, 2] * np.ptp(self.tau_nm))


@dataclass(frozen=True)
class Batch:
    """A round's trials and why they were chosen.

    Attributes
    ----------
    points : list of dict
        Trials with ``ho_m``, ``vc_m_s``, ``cav_ns_mm`` and ``tau_nm`` (None: hold-speed).
    new_level_m : float or None
        The new fitted height, when the round adds one.
    band : tuple or None
        ``(low_m, high_m)`` of the band it splits.
    band_scores : list of dict
        Every band's ``low_m``, ``high_m``, ``n`` and ``score``.
    n_new_level, n_existing : int
        Trials at the new height and at existing heights.
    distance : float
        The distance floor the trials at existing heights keep (``min_distance``, or the
        lower floor that spent the budget).
    """

    points: list
    new_level_m: float | None = None
    band: tuple | None = None
    band_scores: list = field(default_factory=list)
    n_new_level: int = 0
    n_existing: int = 0
    distance: float = 0.0


def point_residuals(errors: Mapping[str, np.ndarray], values: Mapping[str, np.ndarray],
                    combine: str = "max") -> np.ndarray:
    """The residual of each verified point (rule 1 of the module).

    Parameters
    ----------
    errors : mapping
        Metric -> prediction errors at the points (NaN: none).
    values : mapping
        Metric -> simulated values at the points (their mean |value| scales the errors).
    combine : {"max", "sum"}

    Returns
    -------
    ndarray of shape (n,)

    Examples
    --------
    >>> point_residuals({"a": np.array([1.0, -3.0])}, {"a": np.array([2.0, 2.0])})
    array([0.5, 1.5])
    """
    if combine not in ("max", "sum"):
        raise InputError(f"combine must be 'max' or 'sum', got {combine!r}")
    cols = []
    for m, err in errors.items():
        scale = np.nanmean(np.abs(np.asarray(values[m], float)))
        if not np.isfinite(scale) or scale <= 0:
            continue
        cols.append(np.nan_to_num(np.abs(np.asarray(err, float)) / scale, nan=0.0))
    if not cols:
        n = len(next(iter(errors.values()))) if errors else 0
        return np.zeros(n)
    stack = np.column_stack(cols)
    return stack.max(axis=1) if combine == "max" else stack.sum(axis=1)


def band_scores(ho_m, residual, levels_m) -> list:
    """Mean residual of the points in each band between consecutive fitted heights.

    The bands are :func:`~surrogate.checks.height_band`'s, as the closed-loop check's:
    a point at an interior fitted height belongs to the band below it.

    Examples
    --------
    >>> band_scores([0.1, 0.3, 0.35], [1.0, 2.0, 4.0], [0.0, 0.2, 0.4])[1]
    {'low_m': 0.2, 'high_m': 0.4, 'n': 2, 'score': 3.0}
    """
    ho, res = np.asarray(ho_m, float), np.asarray(residual, float)
    lv = np.sort(np.asarray(levels_m, float))
    band = height_band(ho, lv)
    out = []
    for i, (a, b) in enumerate(zip(lv[:-1], lv[1:], strict=True)):
        inside = band == i
        out.append({"low_m": float(a), "high_m": float(b), "n": int(inside.sum()),
                    "score": float(res[inside].mean()) if inside.any() else 0.0})
    return out


def _lhs(n: int, d: int, rng: np.random.Generator) -> np.ndarray:
    """A Latin hypercube of ``n`` points in [0, 1]^d (one point per stratum, centred jitter)."""
    u = (rng.permuted(np.tile(np.arange(n), (d, 1)), axis=1).T + rng.random((n, d))) / n
    return u


def level_batch(ho_m: float, n: int, box: SearchBox, seed: int) -> list:
    """A new level's space-filling batch (rule 2 of the module).

    ``round(n * hold_fraction)`` trials hold the speed (LHS over vc and log
    c_AV), the rest apply a constant tau (LHS over vc, log c_AV and tau);
    without a torque factor every trial holds the speed.

    Examples
    --------
    >>> pts = level_batch(0.05, 10, SearchBox(), seed=0)
    >>> len(pts), sum(p["tau_nm"] is None for p in pts)
    (10, 3)
    """
    rng = np.random.default_rng([int(seed), 1])
    n_hold = n if not box.torque else int(round(n * box.hold_fraction))
    points = []
    for count, hold in ((n_hold, True), (n - n_hold, False)):
        if count <= 0:
            continue
        u = _lhs(count, 3, rng)
        vc, cav, tau = box.unscaled(u)
        for j in range(count):
            points.append(_point(ho_m, vc[j], cav[j], None if hold else tau[j]))
    return points


def _point(ho_m, vc, cav, tau) -> dict:
    return {"ho_m": float(ho_m), "vc_m_s": float(vc), "cav_ns_mm": float(cav),
            "tau_nm": None if tau is None or not math.isfinite(tau) else float(tau)}


def snap_to_levels(ho_m, levels_m) -> np.ndarray:
    """Each height moved to its nearest fitted height (ties: the lower).

    Examples
    --------
    >>> snap_to_levels([0.01, 0.15, 0.26], [0.0, 0.1, 0.2, 0.3])
    array([0. , 0.1, 0.3])
    """
    lv = np.sort(np.asarray(levels_m, float))
    ho = np.asarray(ho_m, float)
    return lv[np.argmin(np.abs(ho[:, None] - lv[None, :]) - 1e-12 * (lv[None, :] < ho[:, None])
                        , axis=1)]


#: The lowest distance floor, as a fraction of ``min_distance``, the greedy pass goes down to.
MIN_FLOOR_FRACTION = 1 / 16


def _candidates(points, residual, levels_m, box, jitter, rng):
    """Snapped points and their seeded neighbours: height, scaled coordinates, hold, weight."""
    ho = snap_to_levels(points["ho_m"], levels_m)
    tau = np.asarray(points["tau_nm"], float) if box.torque else np.full(ho.size, np.nan)
    hold = ~np.isfinite(tau)
    u = box.scaled(points["vc_m_s"], points["cav_ns_mm"], tau)
    u[hold, 2] = 0.0
    hs, us, holds, ws = [ho], [u], [hold], [residual]
    for _ in range(jitter):
        du = rng.normal(scale=0.05, size=u.shape)
        du[hold, 2] = 0.0
        hs.append(ho)
        us.append(np.clip(u + du, 0.0, 1.0))
        holds.append(hold)
        ws.append(residual)
    return np.concatenate(hs), np.vstack(us), np.concatenate(holds), np.concatenate(ws)


def _greedy(order, ho, u, hold, n, min_distance) -> tuple[list, float]:
    """Candidates by score, none within the floor of one chosen; a floor that leaves the
    budget unspent is halved (down to :data:`MIN_FLOOR_FRACTION` of ``min_distance``) and
    the pass repeated over the candidates not taken. Returns the chosen and the floor."""
    chosen, taken, d = [], set(), float(min_distance)
    while True:
        for i in order:
            if len(chosen) >= n:
                break
            if int(i) in taken:
                continue
            near = [j for j in chosen if abs(ho[j] - ho[i]) <= LEVEL_TOL_M
                    and hold[j] == hold[i] and np.linalg.norm(u[j] - u[i]) < d]
            if not near:
                chosen.append(int(i))
                taken.add(int(i))
        if len(chosen) >= n or d <= min_distance * MIN_FLOOR_FRACTION or d <= 0:
            return chosen, d
        d *= 0.5


def choose_batch(points: Mapping[str, np.ndarray], residual, levels_m, *, budget: int,
                 box: SearchBox, new_level_trials: int, seed: int,
                 width: Callable | None = None, min_distance: float = 0.1,
                 min_band_m: float = 0.0, jitter: int = 4) -> Batch:
    """The round's batch (the module's rule).

    Parameters
    ----------
    points : mapping
        The verified points: arrays ``ho_m``, ``vc_m_s``, ``cav_ns_mm``, ``tau_nm``
        (NaN: hold-speed).
    residual : array-like of shape (n,)
        Each point's residual (:func:`point_residuals`).
    levels_m : array-like
        The fitted heights (m), at least two.
    budget : int
        Trials of the round (at least 1).
    box : SearchBox
    new_level_trials : int
        Trials a new height gets (0: no new heights).
    seed : int
    width : callable, optional
        ``width(ho_m, vc_m_s, cav_ns_mm, tau_nm) -> (n,)`` relative interval width of
        the fits at candidates (tau NaN: hold-speed); default 1.
    min_distance : float
        Least distance between two chosen trials of one height and policy (scaled).
    min_band_m : float
        A band narrower than this is not split.
    jitter : int
        Neighbours drawn around each verified point.

    Returns
    -------
    Batch
    """
    lv = np.sort(np.unique(np.asarray(levels_m, float)))
    if lv.size < 2:
        raise InputError(f"levels_m must hold at least two fitted heights, got {lv.size}")
    if budget < 1:
        raise InputError(f"budget must be at least 1 trial, got {budget}")
    residual = np.asarray(residual, float)
    rng = np.random.default_rng([int(seed), 0])
    bands = band_scores(points["ho_m"], residual, lv)
    worst = max(bands, key=lambda b: (b["score"], -b["low_m"]))
    new, band, chosen = None, None, []
    if 0 < new_level_trials <= budget and worst["n"] and \
            worst["high_m"] - worst["low_m"] >= max(min_band_m, 2 * LEVEL_TOL_M):
        new = 0.5 * (worst["low_m"] + worst["high_m"])
        band = (worst["low_m"], worst["high_m"])
        chosen = level_batch(new, new_level_trials, box, seed)
    rest = budget - len(chosen)
    n_new = len(chosen)
    if rest > 0 and residual.size:
        ho, u, hold, w = _candidates(points, residual, lv, box, jitter, rng)
        vc, cav, tau = box.unscaled(u)
        tau = np.where(hold, np.nan, tau)
        wid = np.ones(ho.size) if width is None else np.asarray(width(ho, vc, cav, tau), float)
        score = w * np.nan_to_num(wid, nan=0.0)
        order = np.lexsort((np.arange(ho.size), -score))
        picked, floor = _greedy(order, ho, u, hold, rest, min_distance)
        for i in picked:
            chosen.append(_point(ho[i], vc[i], cav[i], tau[i]))
    else:
        floor = float(min_distance)
    return Batch(points=chosen, new_level_m=new, band=band, band_scores=bands,
                 n_new_level=n_new, n_existing=len(chosen) - n_new, distance=floor)
