"""Figures of the fitted surfaces, in the manner of the paper's Figure 9.

* :func:`plot_surfaces` -- one 3-D axes per metric: the fitted surface of
  every height over the design box (``vc`` by ``c_AV``) with the DoE points
  in the colour of their height; trials that break ``dxw < 8/3 dL`` are
  drawn in yellow, as in the paper. The torque-aware pitch rate is drawn at
  the middle of its torque range.
* :func:`plot_parity` -- predicted against observed, one panel per metric.
* :func:`plot_residuals` -- residual against fitted, one panel per metric.
* :func:`write_figures` -- all of them as PNG files.

Only matplotlib's object API is used (no global state); files are written
atomically.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from surrogate.surfaces.dataset import TAU_METRIC, is_tau_metric
from surrogate.surfaces.validation import frame_predictions

__all__ = ["plot_surfaces", "plot_parity", "plot_residuals", "write_figures", "figure_paths",
           "LABELS"]

LABELS = {
    "delta_ec_j": "ΔEc (J)",
    "pitch_rate_t2_rad_s": "pitch rate at t2 (rad/s)",
    "cdwo_s": "CDWO (s)",
    "dxw_max_m": "Δx_w max (m)",
    TAU_METRIC: "pitch rate at t2, τ model (rad/s)",
}
EXCEED_COLOUR = "yellow"


_HEIGHT_COLOURS = ("tab:blue", "tab:green", "tab:red", "tab:purple", "tab:brown",
                   "tab:cyan", "tab:pink", "tab:gray", "navy", "darkgreen")


def _height_colours(levels):
    return {float(h): _HEIGHT_COLOURS[k % len(_HEIGHT_COLOURS)] for k, h in enumerate(levels)}


def plot_surfaces(fitset, df, metric: str, fig: Figure | None = None, grid: int = 25) -> Figure:
    """Fitted surfaces of ``metric`` at every height with the DoE points."""
    fig = fig or Figure(figsize=(7.0, 5.5))
    ax = fig.add_subplot(projection="3d")
    box = fitset.design_box
    vc = np.linspace(*box["vc_m_s"], grid)
    cav = np.linspace(*box["cav_ns_mm"], grid)
    V, C = np.meshgrid(vc, cav)
    colours = _height_colours(fitset.ho_levels_m)
    extra = []
    if is_tau_metric(metric):
        extra = [np.full(V.size, 0.5 * sum(box["tau_nm"]))]
    pred = frame_predictions(fitset, df, metric)
    for h in fitset.ho_levels_m:
        X = np.column_stack([V.ravel(), C.ravel(), *extra])
        Z = fitset.predict(metric, h, X).reshape(V.shape)
        ax.plot_surface(V, C, Z, color=colours[float(h)], alpha=0.35, linewidth=0)
        at = pred[np.isclose(pred.ho_m, h, rtol=0, atol=1e-9)]
        src = df.loc[at.index]
        ok = ~at.exceeds.to_numpy(bool)
        ax.scatter(src.vc_m_s[ok], src.cav_ns_mm[ok], at.y[ok], color=colours[float(h)], s=10,
                   label=f"hO = {1000 * h:.1f} mm")
        if (~ok).any():
            ax.scatter(src.vc_m_s[~ok], src.cav_ns_mm[~ok], at.y[~ok], color=EXCEED_COLOUR,
                       edgecolor="k", linewidth=0.3, s=14)
    ax.scatter([], [], [], color=EXCEED_COLOUR, edgecolor="k", label="Δx_w ≥ 8/3 ΔL")
    ax.set_xlabel("vc (m/s)")
    ax.set_ylabel("c_AV (Ns/mm)")
    ax.set_zlabel(LABELS.get(metric, metric))
    ax.legend(fontsize=7, loc="upper left")
    ax.set_title(LABELS.get(metric, metric))
    return fig


def _panels(fitset, n):
    cols = min(n, 3)
    rows = int(np.ceil(n / cols))
    fig = Figure(figsize=(4.0 * cols, 3.6 * rows), layout="constrained")
    return fig, [fig.add_subplot(rows, cols, k + 1) for k in range(n)]


def plot_parity(fitset, df) -> Figure:
    """Predicted against observed for every metric (colour: height)."""
    fig, axes = _panels(fitset, len(fitset.metrics))
    colours = _height_colours(fitset.ho_levels_m)
    for ax, metric in zip(axes, fitset.metrics, strict=True):
        pred = frame_predictions(fitset, df, metric)
        for h, part in pred.groupby("ho_m"):
            ax.scatter(part.y, part.yhat, s=8, color=colours.get(float(h), "grey"),
                       label=f"{1000 * h:.1f} mm")
        lim = [np.nanmin(pred[["y", "yhat"]].to_numpy()), np.nanmax(pred[["y", "yhat"]].to_numpy())]
        ax.plot(lim, lim, "k--", linewidth=0.8)
        ax.set_xlabel("observed")
        ax.set_ylabel("predicted")
        ax.set_title(LABELS.get(metric, metric), fontsize=9)
    axes[0].legend(fontsize=7, title="hO")
    return fig


def plot_residuals(fitset, df) -> Figure:
    """Residual (observed - predicted) against predicted for every metric."""
    fig, axes = _panels(fitset, len(fitset.metrics))
    colours = _height_colours(fitset.ho_levels_m)
    for ax, metric in zip(axes, fitset.metrics, strict=True):
        pred = frame_predictions(fitset, df, metric)
        for h, part in pred.groupby("ho_m"):
            ax.scatter(part.yhat, part.y - part.yhat, s=8, color=colours.get(float(h), "grey"),
                       label=f"{1000 * h:.1f} mm")
        ax.axhline(0.0, color="k", linewidth=0.8)
        ax.set_xlabel("predicted")
        ax.set_ylabel("residual")
        ax.set_title(LABELS.get(metric, metric), fontsize=9)
    axes[0].legend(fontsize=7, title="hO")
    return fig


def _save(fig: Figure, path: Path) -> Path:
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=".png", dir=path.parent)
    os.close(fd)
    try:
        fig.savefig(tmp, dpi=120)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def figure_paths(fitset, outdir) -> list:
    """The files :func:`write_figures` writes, in its order."""
    outdir = Path(outdir)
    surfaces = [outdir / f"surface_{m.replace('@', '_at_')}.png" for m in fitset.metrics]
    return [*surfaces, outdir / "parity.png", outdir / "residuals.png"]


def write_figures(fitset, df, outdir) -> list:
    """Write ``surface_<metric>.png``, ``parity.png`` and ``residuals.png``."""
    Path(outdir).mkdir(parents=True, exist_ok=True)
    *surfaces, parity, residuals = figure_paths(fitset, outdir)
    paths = [_save(plot_surfaces(fitset, df, metric), path)
             for metric, path in zip(fitset.metrics, surfaces, strict=True)]
    paths.append(_save(plot_parity(fitset, df), parity))
    paths.append(_save(plot_residuals(fitset, df), residuals))
    return paths
