"""MDF4 logs of the first verification points, with the table and with the baseline.

:func:`write_point_mdfs` simulates each of the first ``n`` verification points again
in this process, in closed loop with the table (its Python lookup and its flight
law's Python twin) and with the baseline, through the verification's loop without
measurement noise (:func:`surrogate.verify.traces.closed_loop_trajectories`), and
writes each run as an MDF4 file (:func:`surrogate.sim.mdf.write_mdf`):
``pointKKK_table.mf4`` and ``pointKKK_baseline.mf4``, ``KKK`` the point's row in
the per-point results. The runner's trials and store are not involved.

Examples
--------
>>> mdf_dir("run/verify/verify.csv").as_posix()
'run/verify/mdf'
>>> mdf_name(3, "baseline")
'point003_baseline.mf4'
"""

from __future__ import annotations

import re
from pathlib import Path

__all__ = ["mdf_dir", "mdf_name", "write_point_mdfs", "ARMS"]

#: The arms written per point, in this order.
ARMS = ("table", "baseline")
_NAME = re.compile(r"^point\d{3,}_(table|baseline)\.mf4$")


def mdf_dir(out) -> Path:
    """The directory of the MDF4 files beside the per-point results ``out``."""
    return Path(out).parent / "mdf"


def mdf_name(k: int, arm: str) -> str:
    """The file name of point ``k``'s run with ``arm``."""
    return f"point{k:03d}_{arm}.mf4"


def write_point_mdfs(table, sim_config, points, n: int, loop, cav_max_ns_mm: float,
                     out_dir) -> list[Path]:
    """Write the MDF4 files of the first ``n`` points (two per point), as one set.

    Parameters
    ----------
    table : CrossingTable
    sim_config : SimConfig
    points : pandas.DataFrame
        The per-point results (columns ``vc_m_s``, ``ho_m``); all points if fewer than ``n``.
    n : int
        Number of points.
    loop : LoopSettings
        The verification's loop (its detection distance and damper lag are used).
    cav_max_ns_mm : float
        The maximum damping (the baseline's, and the table's before detection).
    out_dir : str or Path
        The directory (created if missing); files of an earlier, larger set are removed.

    Returns
    -------
    list of Path
        The files written, point by point, table before baseline.
    """
    from surrogate._atomic import write_set
    from surrogate.sim.mdf import mdf_bytes, require_asammdf
    from surrogate.verify.traces import closed_loop_trajectories

    require_asammdf("mdf_points")
    chosen = list(zip(points["vc_m_s"].to_numpy(float)[:n], points["ho_m"].to_numpy(float)[:n],
                      strict=True))
    runs = closed_loop_trajectories(table, sim_config, chosen, loop.detection_distance_m,
                                    loop.damper_time_constant_s, cav_max_ns_mm)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    files = {}
    for k, run in enumerate(runs):
        for arm in ARMS:
            traj, row = run["arms"][arm]
            props = {"point": k, "arm": arm, "vc_m_s": run["vc_m_s"], "ho_m": run["ho_m"],
                     "detection_distance_m": loop.detection_distance_m,
                     "damper_time_constant_s": loop.damper_time_constant_s,
                     "cav_max_ns_mm": cav_max_ns_mm, "measurement_noise": "none"}
            what = ("the table's decision (Python lookup) and its flight law"
                    if arm == "table" else "the baseline (maximum damping, hold speed)")
            files[out_dir / mdf_name(k, arm)] = mdf_bytes(
                traj, row, props, f"Verification point {k} in closed loop with {what}")
    written = write_set(files)
    for p in out_dir.iterdir():
        if _NAME.match(p.name) and p not in files:
            p.unlink()
    return written
