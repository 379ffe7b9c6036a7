"""Figures of one trial in the manner of the paper's Figures 5-8 and Figure 1."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

__all__ = ["plot_trials", "render_frames"]

_PANELS = (
    ("vx_m_s", "chassis speed (m/s)", "Fig. 5a"),
    ("ec_j", "chassis kinetic energy (J)", "Fig. 5b"),
    ("pitch_deg", "pitch angle, nose up (deg)", "Fig. 6a"),
    ("pitch_rate_rad_s", "pitch rate (rad/s)", "Fig. 6b"),
    ("accel_x_m_s2", "chassis acceleration (m/s²)", "Fig. 7a"),
    ("tau_front_nm", "front wheel torque (N m)", "Fig. 7b"),
    ("pe_j", "chassis potential energy (J)", "Fig. 8a"),
)


def plot_trials(results, path, labels=None):
    """Draw the curves of one or more trials (Figures 5-8) to ``path`` (PNG/SVG/PDF).

    Parameters
    ----------
    results : sequence of CrossingResult
    path : str or Path
    labels : sequence of str, optional
        Legend entries (default: c_AV of each trial).
    """
    from surrogate._plotting import pyplot

    plt = pyplot()

    fig, axes = plt.subplots(4, 2, figsize=(11, 12), constrained_layout=True)
    axes = axes.ravel()
    accel = []
    for k, res in enumerate(results):
        s = res.series()
        s["pitch_deg"] = np.degrees(s["pitch_rad"])
        accel.append(s["accel_x_m_s2"].to_numpy(float))
        row = res.row
        label = labels[k] if labels else f"c_AV = {row['cav_ns_mm']:g} Ns/mm"
        events = [row[e] for e in ("t1_s", "t2_s", "t3_s")]
        idx = [int(np.searchsorted(s["t_s"], e)) for e in events if not math.isnan(e)]
        idx = [min(i, len(s) - 1) for i in idx]
        for ax, (col, ylabel, fig_name) in zip(axes[:7], _PANELS, strict=True):
            (line,) = ax.plot(s["t_s"], s[col], lw=1.2, label=label)
            ax.plot(s["t_s"].iloc[idx], s[col].iloc[idx], "o", color=line.get_color(), ms=5)
            ax.set_xlabel("time (s)")
            ax.set_ylabel(ylabel)
            ax.set_title(fig_name, fontsize=9, loc="left")
        ax = axes[7]
        (line,) = ax.plot(-1e3 * s["wheel_dx_m"], 1e3 * s["wheel_dz_m"], lw=1.2, label=label)
        ax.plot(-1e3 * s["wheel_dx_m"].iloc[idx], 1e3 * s["wheel_dz_m"].iloc[idx], "o",
                color=line.get_color(), ms=5)
        ax.set_xlabel("rearward wheel travel from C_p (mm)")
        ax.set_ylabel("vertical compression (mm)")
        ax.set_title("Fig. 8b: wheel centre relative to the chassis", fontsize=9, loc="left")
        limit = row["dxw_limit_m"] * 1e3
        ax.axvline(limit, color="0.5", ls="--", lw=0.8)
    _clip_spikes(axes[4], np.concatenate(accel) if accel else np.zeros(0))
    axes[0].legend(fontsize=8)
    r0 = results[0].row
    fig.suptitle(f"hO = {r0['ho_m'] * 1e3:.1f} mm, vc = {r0['vc_m_s']:g} m/s "
                 "(points: t1, t2, t3)")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def spike_limits(values, quantile: float = 0.005, factor: float = 3.0):
    """Axis limits that keep a curve readable past a few impact spikes, or None.

    The limits are the ``quantile`` and ``1 - quantile`` quantiles of the finite
    values, widened by 10 %; None when the whole range is within ``factor`` times
    that span (nothing to clip).

    Examples
    --------
    >>> v = np.r_[np.sin(np.linspace(0, 6, 1000)), -15000.0]
    >>> lo, hi = spike_limits(v)
    >>> bool(-1.2 < lo < -0.9 and 0.9 < hi < 1.2)
    True
    >>> spike_limits(np.sin(np.linspace(0, 6, 1000))) is None
    True
    """
    v = np.asarray(values, float)
    v = v[np.isfinite(v)]
    if v.size < 10:
        return None
    lo, hi = np.quantile(v, [quantile, 1.0 - quantile])
    span = max(hi - lo, 1e-12)
    if v.max() - v.min() <= factor * span:
        return None
    return float(lo - 0.1 * span), float(hi + 0.1 * span)


def _clip_spikes(ax, values) -> None:
    """Clip the axis to :func:`spike_limits` and say in its title how far the spikes go."""
    lim = spike_limits(values)
    if lim is None:
        return
    v = np.asarray(values, float)
    v = v[np.isfinite(v)]
    ax.set_ylim(*lim)
    peak = v[np.argmax(np.abs(v))]
    ax.set_title(f"{ax.get_title()} (axis clipped; impact spikes reach {peak:.3g})",
                 fontsize=9, loc="left")


def render_frames(result, outdir, width=640, height=360):
    """Render snapshots before the crossing, at t1, t2 and t3 (headless pybullet).

    The recorded joint positions are set on a fresh copy of the multibody and
    drawn with pybullet's TinyRenderer, in the manner of the paper's Figure 1.

    Returns
    -------
    list of Path
        The PNG files written.
    """
    from surrogate._plotting import pyplot
    from surrogate._pybullet import pybullet as p
    from surrogate.sim.model import JOINTS, build_terrain, build_vehicle

    plt = pyplot()

    traj = result.trajectory
    row = result.row
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    client = p.connect(p.DIRECT)
    written = []
    try:
        body = build_vehicle(client, traj.config, traj.geometry)
        build_terrain(client, traj.trial.ho_m, traj.x0_m, traj.config.obstacle.depth_m)
        t = traj["t"]
        moments = [("a-before", 0.0), ("b-t1", row["t1_s"]), ("c-t2", row["t2_s"]),
                   ("d-t3", row["t3_s"])]
        proj = p.computeProjectionMatrixFOV(40, width / height, 0.05, 20, physicsClientId=client)
        for name, when in moments:
            if when is None or math.isnan(when):
                continue
            i = min(int(np.searchsorted(t, when)), len(t) - 1)
            q = {"x": traj["x"][i], "z": traj["z"][i], "pitch": traj["theta"][i],
                 "fl_long": traj["qfx"][i], "fr_long": traj["qfx"][i],
                 "fl_vert": traj["qfz"][i], "fr_vert": traj["qfz"][i],
                 "rl_vert": traj["qrz"][i], "rr_vert": traj["qrz"][i]}
            for jn, val in q.items():
                p.resetJointState(body, JOINTS[jn], float(val), 0.0, physicsClientId=client)
            target = [float(traj["x"][i]), 0.0, max(0.12, float(traj["z"][i]))]
            view = p.computeViewMatrixFromYawPitchRoll(target, 1.0, 10, -8, 0, 2,
                                                       physicsClientId=client)
            img = p.getCameraImage(width, height, view, proj, renderer=p.ER_TINY_RENDERER,
                                   physicsClientId=client)
            rgb = np.reshape(np.asarray(img[2], dtype=np.uint8), (height, width, 4))[:, :, :3]
            fig, ax = plt.subplots(figsize=(width / 100, height / 100), dpi=100)
            ax.imshow(rgb)
            ax.set_axis_off()
            ax.set_title(f"{name[2:]}  t = {t[i]:.3f} s", fontsize=9)
            out = outdir / f"frame-{name}.png"
            fig.savefig(out, dpi=100, bbox_inches="tight")
            plt.close(fig)
            written.append(out)
    finally:
        p.disconnect(physicsClientId=client)
    return written
