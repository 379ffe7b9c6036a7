"""The verification's figures.

* :func:`sweep_figure` -- improvement against noise level and damper lag (a file);
* :func:`tipover_maps` -- the tip-over rate of each arm over vc × hO bins;
* :func:`pitch_time_figure` -- pitch against time of a few points, table and baseline;
* :func:`landing_sweep_figure` -- the tip-over rate at each level of the landing sweep.

The last three return a :class:`matplotlib.figure.Figure` (object API, no global state).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

__all__ = ["sweep_figure", "tipover_maps", "pitch_time_figure", "landing_sweep_figure"]

_ARM_TITLES = {"table": "table and its law", "law": "baseline decisions and the law",
               "baseline": "baseline, no law"}


def sweep_figure(sweep, out) -> Path:
    """Mean improvement of the scalarised objective (and the fraction no worse than the
    baseline), with 95 % intervals, against noise level and damper lag; written to ``out``."""
    from surrogate._plotting import pyplot

    plt = pyplot()

    main = sweep[sweep["kind"] == "main"]
    fig, axes = plt.subplots(2, 2, figsize=(9.0, 6.0), constrained_layout=True)
    for col, (kind, x, label) in enumerate((("noise", "sigma_ho_m", "noise sigma of hO (mm); "
                                             "sigma of vc beside each point (m/s)"),
                                            ("lag", "damper_time_constant_s",
                                             "damper time constant (s)"))):
        d = pd.concat([main, sweep[sweep["kind"] == kind]]).sort_values(x)
        xs = d[x].to_numpy(float) * (1e3 if kind == "noise" else 1.0)
        for row, (y, ylab) in enumerate((("improvement_score", "mean improvement of the\n"
                                          "scalarised objective (baseline - table)"),
                                         ("no_worse", "fraction no worse\nthan the baseline"))):
            ax = axes[row, col]
            m = d[y].to_numpy(float)
            lo, hi = d[f"{y}_lo"].to_numpy(float), d[f"{y}_hi"].to_numpy(float)
            err = [np.clip(m - lo, 0.0, None), np.clip(hi - m, 0.0, None)]
            ax.errorbar(xs, m, yerr=err, marker="o", capsize=3)
            if row == 0:
                ax.axhline(0.0, color="0.6", lw=0.8)
            else:
                ax.set_ylim(-0.02, 1.02)
            if kind == "noise" and row == 0:
                for xi, yi, sv in zip(xs, m, d["sigma_vc_m_s"], strict=True):
                    ax.annotate(f"{sv:g}", (xi, yi), textcoords="offset points", xytext=(4, 4),
                                fontsize=8)
            ax.set_xlabel(label)
            ax.set_ylabel(ylab)
    fig.suptitle("Closed loop: main points and the sweep (95 % intervals)")
    out = Path(out)
    tmp = out.with_name(out.stem + ".tmp.png")
    fig.savefig(tmp, dpi=110)
    plt.close(fig)
    tmp.replace(out)
    return out


def tipover_maps(points, arms=("table", "law", "baseline"), bins: int = 4):
    """Heatmaps of the tip-over rate of each arm over ``bins`` x ``bins`` vc × hO bins (the
    same bins for every arm), the rate and the number of points printed in each cell."""
    from matplotlib.figure import Figure

    from surrogate.verify.frames import ARM_SUFFIXES
    from surrogate.verify.landing import tipover_map

    arms = [a for a in arms if f"tipped_over{ARM_SUFFIXES[a]}" in points]
    fig = Figure(figsize=(3.6 * len(arms) + 0.8, 3.6), layout="constrained")
    im = None
    for k, arm in enumerate(arms):
        m = tipover_map(points, ARM_SUFFIXES[arm], bins)
        ax = fig.add_subplot(1, len(arms), k + 1)
        ve, he = m["vc_edges_m_s"], 1e3 * m["ho_edges_m"]
        im = ax.pcolormesh(ve, he, m["rate"].T, cmap="Reds", vmin=0.0, vmax=1.0)
        for i in range(ve.size - 1):
            for j in range(he.size - 1):
                r, n = m["rate"][i, j], m["n"][i, j]
                text = "n 0" if n == 0 else f"{100 * r:.0f} %\nn {n}"
                ax.text(0.5 * (ve[i] + ve[i + 1]), 0.5 * (he[j] + he[j + 1]), text,
                        ha="center", va="center", fontsize=8,
                        color="white" if n and r > 0.6 else "black")
        ax.set_xlabel("vc (m/s)")
        ax.set_ylabel("hO (mm)")
        ax.set_title(_ARM_TITLES[arm], fontsize=9)
    if im is not None:
        fig.colorbar(im, ax=fig.axes, label="tip-over rate", shrink=0.9)
    return fig


def pitch_time_figure(traces):
    """Pitch (deg) against time of each traced point, table and baseline, take-off (▲) and
    landing (▼) marked; :func:`surrogate.verify.traces.pitch_traces` gives ``traces``."""
    from matplotlib.figure import Figure

    n = max(len(traces), 1)
    fig = Figure(figsize=(3.7 * n, 3.3), layout="constrained")
    styles = {"table": ("tab:blue", "-"), "baseline": ("tab:red", "--")}
    for k, tr in enumerate(traces):
        ax = fig.add_subplot(1, n, k + 1)
        for arm, d in tr["arms"].items():
            color, ls = styles.get(arm, ("0.3", ":"))
            t, p = np.asarray(d["t_s"], float), np.asarray(d["pitch_deg"], float)
            tip = " (tips over)" if d["tipped_over"] else ""
            ax.plot(t, p, color=color, ls=ls, lw=1.2, label=f"{arm}{tip}")
            for key, marker in (("takeoff_s", "^"), ("landing_s", "v")):
                ts = d[key]
                if np.isfinite(ts) and t.size:
                    ax.plot([ts], [np.interp(ts, t, p)], marker=marker, color=color, ms=7,
                            ls="none")
        events = [d[key] for d in tr["arms"].values() for key in ("takeoff_s", "landing_s")]
        events = [e for e in events if np.isfinite(e)]
        if events:  # the flight and a little either side
            ax.set_xlim(max(min(events) - 0.2, 0.0), max(events) + 0.2)
        ax.axhline(0.0, color="0.6", lw=0.8)
        ax.set_xlabel("time (s)")
        ax.set_ylabel("pitch, nose-up (deg)")
        ax.set_title(f"vc {tr['vc_m_s']:.3g} m/s, hO {1e3 * tr['ho_m']:.3g} mm", fontsize=9)
        ax.legend(fontsize=7, loc="best")
        ax.grid(alpha=0.3)
    return fig


def landing_sweep_figure(rows):
    """Tip-over rate (95 % Wilson interval) at each level of the landing sweep, the nominal
    level's rate as a line; ``rows`` as in ``summary["landing"]["sweep"]``."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8.0, 0.45 * max(len(rows), 2) + 1.2), layout="constrained")
    ax = fig.add_subplot(1, 1, 1)
    y = np.arange(len(rows))[::-1]
    f = np.array([r["tipped_over"]["fraction"] for r in rows], float)
    lo = np.array([r["tipped_over"]["lo"] for r in rows], float)
    hi = np.array([r["tipped_over"]["hi"] for r in rows], float)
    ax.errorbar(100 * f, y, xerr=[100 * np.clip(f - lo, 0, None), 100 * np.clip(hi - f, 0,
                None)], marker="o", ls="none", capsize=3)
    if rows:
        ax.axvline(100 * f[0], color="0.6", lw=0.8, ls="--")
    ax.set_yticks(y, [f"{r['label']} (n {r['n']})" for r in rows], fontsize=8)
    ax.set_xlim(-2, 102)
    ax.set_xlabel("tip-over rate with the table and its law (%)")
    ax.grid(alpha=0.3, axis="x")
    return fig
