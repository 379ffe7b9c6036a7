"""Calibrate the fits' conformal intervals on closed-loop outcomes.

:func:`calibrate_fits` takes the per-point frames of earlier verifications
(``verify.csv``: the decisions and the simulated metrics), computes the
decision models' CV+ interval of every metric at each point (the τ-aware
surrogate under a constant torque, as the prediction error does), scores the
outcomes against them (or against the intervals of the fits each closed loop checked,
``scored_by``) and sets the split-conformal factors of
:class:`~surrogate.surfaces.calibration.Calibration` on the fits: from then on
``fits.predict_interval(..., kind="conformal")`` is the calibrated interval.
The points compared are those of the prediction error (the simulations that
ran; the landing pitch on the landings on wheels).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from surrogate.errors import InputError
from surrogate.surfaces.calibration import Calibration, scores_of
from surrogate.surfaces.dataset import lands_on_wheels
from surrogate.surfaces.decision import CONFORMAL_LEVELS
from surrogate.verify.coverage import conformal_intervals
from surrogate.verify.frames import LANDING

__all__ = ["calibrate_fits"]


def _compared(df: pd.DataFrame, m: str) -> np.ndarray:
    sel = (df["status"] == "ok").to_numpy() & np.isfinite(df[m].to_numpy(float))
    if m == LANDING and "lands_on_wheels" in df:
        sel &= lands_on_wheels(df).to_numpy()
    return sel


def _scores(fits, decision, df: pd.DataFrame, m: str) -> dict:
    """``{level: scores}`` of the points of ``df`` (NaN where not compared)."""
    n = len(df)
    tau = pd.to_numeric(df["tau_nm"], errors="coerce").to_numpy(float)
    if "torque_policy" in df:
        tau = np.where(df["torque_policy"].astype(str) == "constant", tau, np.nan)
    sel = _compared(df, m)
    y = np.where(sel, df[m].to_numpy(float), np.nan)  # NaN scores where not compared
    cols = [df[c].to_numpy(float) for c in ("vc_m_s", "ho_m", "cav_ns_mm")]
    out = {lv: np.full(n, np.nan) for lv in CONFORMAL_LEVELS}
    for lv in CONFORMAL_LEVELS:
        try:
            lo, hi = conformal_intervals(fits, decision, m, cols[0], cols[1], cols[2], tau, lv)
        except InputError:  # too few trials for the level: it stays uncalibrated
            continue
        out[lv] = scores_of(y, lo, hi)
    return out


def calibrate_fits(fits, frames, scored_by=None) -> Calibration:
    """Set on ``fits`` the closed-loop calibration of its conformal intervals.

    Parameters
    ----------
    fits : FitSet
        Fits with decision models (``fits.decision``): the ones calibrated.
    frames : sequence of pandas.DataFrame
        Per-point frames of verifications (``verify.csv``), the calibration set.
    scored_by : sequence of FitSet, optional
        For each frame, the fits whose intervals score it (default: ``fits``). A
        refinement round scores each earlier closed loop with the fits that were
        checked on it: its own fits have trials chosen next to those points, and
        scoring them there would flatter them. The factors (scores in units of the
        CV+ half-width) then carry over to ``fits``, in the bands of ``fits``' heights.

    Returns
    -------
    Calibration
        Also set as ``fits.decision.calibration`` (it enters the fits' JSON and digest).
    """
    decision = getattr(fits, "decision", None)
    frames = list(frames)
    scorers = [fits] * len(frames) if scored_by is None else list(scored_by)
    if decision is None or any(getattr(f, "decision", None) is None for f in scorers):
        raise InputError("calibrating intervals on the closed loop needs fits with decision "
                         "models; refit with decision = true ([fit] of the study)")
    if len(scorers) != len(frames):
        raise InputError(f"calibration: {len(scorers)} fits score {len(frames)} frames; give "
                         "one fits per frame")
    scores, ho = {}, {}
    for m in decision.chosen:
        parts = [(f.decision.uncalibrated(), df) for f, df in zip(scorers, frames, strict=True)
                 if m in df and m in f.decision.chosen]
        if not parts:
            continue
        per = [_scores(f, f.decision.uncalibrated(), df, m)
               for f, df in zip(scorers, frames, strict=True)
               if m in df and m in f.decision.chosen]
        scores[m] = {lv: np.concatenate([p[lv] for p in per]) for lv in CONFORMAL_LEVELS}
        ho[m] = np.concatenate([df["ho_m"].to_numpy(float) for _, df in parts])
    cal = Calibration.fit(scores, ho, fits.ho_levels_m, CONFORMAL_LEVELS)
    decision.calibration = cal
    return cal
