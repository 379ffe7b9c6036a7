"""Pitch against time of a few verification points, simulated again in this process.

:func:`flying_points` picks, among the points where the vehicle flew, one per band of
speed; :func:`pitch_traces` simulates each in closed loop with the table (its
decisions and its flight law's Python twin) and with the baseline (maximum damping,
hold speed, no law), through the same loop as the verification (no measurement
noise), and returns the chassis pitch against time with the take-off and the landing;
:func:`closed_loop_trajectories` returns those runs' whole trajectories.
"""

from __future__ import annotations

import math

import numpy as np

from surrogate.control import BaselineLookup, ControllerSpec, TableController, TableLookup

__all__ = ["flying_points", "pitch_traces", "closed_loop_trajectories"]


def flying_points(points, n: int = 3) -> list[tuple[float, float]]:
    """``(vc_m_s, ho_m)`` of up to ``n`` points that flew, one per equal band of their speeds.

    A point flew when its ``airborne_s`` is positive in the table's or the baseline's run;
    in each band the point nearest the band's middle speed is taken.

    Examples
    --------
    >>> import pandas as pd
    >>> df = pd.DataFrame({"vc_m_s": [3.0, 8.0, 9.0, 12.0, 15.0], "ho_m": [0.02] * 5,
    ...                    "airborne_s": [0.0, 0.05, 0.06, 0.08, 0.1]})
    >>> [v for v, _h in flying_points(df, 2)]
    [9.0, 12.0]
    """
    air = np.zeros(len(points), bool)
    for col in ("airborne_s", "airborne_s_baseline"):
        if col in points:
            a = points[col].to_numpy(float)
            air |= np.isfinite(a) & (a > 0.0)
    vc, ho = points["vc_m_s"].to_numpy(float)[air], points["ho_m"].to_numpy(float)[air]
    if vc.size == 0 or n < 1:
        return []
    edges = np.linspace(vc.min(), vc.max(), n + 1)
    out = []
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        sel = np.flatnonzero((vc >= a) & (vc <= b))
        if sel.size:
            k = sel[np.argmin(np.abs(vc[sel] - 0.5 * (a + b)))]
            if (float(vc[k]), float(ho[k])) not in out:
                out.append((float(vc[k]), float(ho[k])))
    return out


def _trajectory(vc, ho, cfg, spec, lookup, law):
    """The closed-loop trajectory of one point and its metrics."""
    from surrogate.sim import validate_trial
    from surrogate.sim.metrics import compute_metrics
    from surrogate.sim.stepper import run_trial

    t = validate_trial(ho, vc, spec.initial_cav_ns_mm, None, cfg)
    extra = {} if law is None else {"flight_law": law}
    ctrl = TableController(spec, lookup, cfg.drive, t.vc_m_s,
                           wheel_radius_m=cfg.vehicle.wheel_radius_m, **extra)
    traj = run_trial(t, cfg, controller=ctrl)
    return traj, compute_metrics(traj)


def _pitch(traj, row):
    landing = row.get("landing_s", math.nan)
    air = row.get("airborne_s", math.nan)
    takeoff = landing - air if math.isfinite(air) and air > 0.0 else math.nan
    return {"t_s": np.asarray(traj["t"], float).copy(),
            "pitch_deg": -np.degrees(np.asarray(traj["theta"], float)),
            "takeoff_s": float(takeoff), "landing_s": float(landing),
            "tipped_over": bool(row.get("tipped_over")),
            "landing_pitch_deg": float(row.get("landing_pitch_deg", math.nan)),
            "status": row.get("status")}


def closed_loop_trajectories(table, sim_config, points, detection_distance_m: float,
                             damper_time_constant_s: float, cav_max_ns_mm: float) -> list[dict]:
    """The closed-loop trajectory of each point with the table (and its law) and the baseline.

    The arguments are those of :func:`pitch_traces`.

    Returns
    -------
    list of dict
        Per point: ``vc_m_s``, ``ho_m`` and ``arms`` (``table``, ``baseline``), each a
        ``(Trajectory, metrics)`` pair.
    """
    import dataclasses

    from surrogate.control.flight_meta import flight_law_of

    cfg = sim_config
    if getattr(cfg, "flight", None) is not None and cfg.flight.enabled:
        cfg = dataclasses.replace(cfg, flight=dataclasses.replace(cfg.flight, enabled=False))
    loop = dict(detection_distance_m=float(detection_distance_m),
                damper_time_constant_s=float(damper_time_constant_s),
                initial_cav_ns_mm=float(cav_max_ns_mm))
    look = TableLookup(table)
    has_law = table.meta.get("flight") is not None
    out = []
    for vc, ho in points:
        arms = {
            "table": _trajectory(vc, ho, cfg, ControllerSpec(
                "in-process", "python", flight="python" if has_law else "", **loop), look,
                flight_law_of(table)),
            "baseline": _trajectory(vc, ho, cfg, ControllerSpec("baseline", "baseline", **loop),
                                    BaselineLookup(cav_max_ns_mm), None),
        }
        out.append({"vc_m_s": float(vc), "ho_m": float(ho), "arms": arms})
    return out


def pitch_traces(table, sim_config, points, detection_distance_m: float,
                 damper_time_constant_s: float, cav_max_ns_mm: float) -> list[dict]:
    """Pitch against time of each point with the table (and its law) and with the baseline.

    Parameters
    ----------
    table : CrossingTable
        The table (its flight law, if any, runs as its Python twin).
    sim_config : SimConfig
    points : sequence of (vc_m_s, ho_m)
    detection_distance_m, damper_time_constant_s, cav_max_ns_mm : float
        The verification's loop and the maximum damping.

    Returns
    -------
    list of dict
        Per point: ``vc_m_s``, ``ho_m`` and ``arms`` (``table``, ``baseline``), each with
        ``t_s``, ``pitch_deg`` (nose-up positive), ``takeoff_s``, ``landing_s`` (NaN
        without them), ``tipped_over``, ``landing_pitch_deg`` and ``status``.
    """
    runs = closed_loop_trajectories(table, sim_config, points, detection_distance_m,
                                    damper_time_constant_s, cav_max_ns_mm)
    return [{**run, "arms": {arm: _pitch(*pair) for arm, pair in run["arms"].items()}}
            for run in runs]
