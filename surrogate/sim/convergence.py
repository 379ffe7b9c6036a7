"""Time-step convergence: the trajectory error of a run against a finer one."""

from __future__ import annotations

import dataclasses

import numpy as np

__all__ = ["TRACKED_SIGNALS", "trajectory_error", "crossing_error", "refined_config"]

#: Signals compared (recorded field, description): chassis vx, vz, pitch rate and
#: the front wheel's longitudinal travel.
TRACKED_SIGNALS = (("vx", "chassis vx"), ("vz", "chassis vz"),
                   ("theta_dot", "pitch rate"), ("qfx", "front-wheel travel"))


def crossing_error(result, reference) -> dict:
    """:func:`trajectory_error` of two :class:`~surrogate.sim.CrossingResult` over the
    crossing: from the start to the first landing of either run (the whole run if
    neither lands)."""
    landings = [r.row["landing_s"] for r in (result, reference)]
    landings = [x for x in landings if np.isfinite(x) and x > 0]
    until = min(landings) if landings else None
    return trajectory_error(result.trajectory, reference.trajectory, until_s=until)


def refined_config(cfg, factor: int = 10):
    """The same model with every step ``factor`` times finer."""
    sol = dataclasses.replace(cfg.solver, time_step_s=cfg.solver.time_step_s / factor)
    return dataclasses.replace(cfg, solver=sol)


def trajectory_error(traj, reference, until_s: float | None = None) -> dict:
    """RMS difference of each tracked signal over the common time span (up to
    ``until_s`` if given), relative to the signal's range over that span of the
    reference run.

    The reference is interpolated linearly onto the samples of ``traj``; the
    mean is weighted by the steps of ``traj``.

    Returns
    -------
    dict
        ``{field: relative RMS error}`` for the fields of :data:`TRACKED_SIGNALS`.
    """
    t, tr = traj["t"], reference["t"]
    end = tr[-1] if until_s is None else min(tr[-1], until_s)
    keep = t < end if until_s is not None else t <= end
    out = {}
    for name, _ in TRACKED_SIGNALS:
        ref = reference[name]
        span = float(np.ptp(ref[tr < end] if until_s is not None else ref))
        diff = traj[name][keep] - np.interp(t[keep], tr, ref)
        w = traj["dt"][keep]
        rms = float(np.sqrt(np.average(diff**2, weights=w)))
        out[name] = rms / span if span > 0 else rms
    return out
