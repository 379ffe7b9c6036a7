"""Figures of the crossing table and of the Pareto sets behind it.

* :func:`table_heatmaps` -- c_AV, τ (blank where the drive holds the speed) and,
  for a table of torque policies, the policy of every cell over speed x height,
  each cell printing its value, fallback cells crossed out.
* :func:`pareto_cells` / :func:`pareto_choices` / :func:`pareto_fronts` -- the
  Pareto sets of cells at low, middle and high speed and height, the table's
  choice (read from the table, with its feasibility and binding constraints)
  starred.
* :func:`write_figures` -- the files of ``surrogate optimise --figures``: the
  heatmaps and the Pareto fronts of the cells with the most trade-off.

Only matplotlib's object API is used (no global state, no display).
"""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from surrogate._plotting import readable
from surrogate.optimise.methods import objective_ranges
from surrogate.optimise.pareto import epsilon_front, nondominated

__all__ = ["BINDING_WORDS", "table_heatmaps", "pareto_cells", "pareto_choices",
           "choice_status", "pareto_fronts", "write_figures"]

log = logging.getLogger(__name__)

#: The binding constraints and fallback reasons of a table's cells in words.
BINDING_WORDS = {
    "none": "none", "cav_min": "c_AV at its minimum", "cav_max": "c_AV at its maximum",
    "dxw": "wheel travel limit", "p_tip": "P(tip-over)", "p_cross": "P(cross)",
    "baseline": "kept the baseline", "grip": "grip", "tau_max": "τ at its maximum",
    "tau_max_grip": "τ at the grip's maximum", "tau_min": "τ at its minimum",
    "tau": "torque range", "extrapolated": "beyond the speeds of the trials",
    "constant": "constant τ", "hold-speed": "hold speed",
}

#: Most cells of a heatmap whose values are printed in them.
ANNOTATED_CELLS_MAX = 900


def _annotate(ax, ho_mm, vc, z, fmt, size):
    for i in range(vc.size):
        for j in range(ho_mm.size):
            if np.isfinite(z[i, j]):
                ax.text(ho_mm[j], vc[i], fmt.format(z[i, j]), ha="center", va="center",
                        fontsize=size, color="white" if z[i, j] < np.nanmean(z) else "black")


def _policy_grid(table):
    """1 where the cell applies a constant torque, 0 where the drive holds the speed
    (every cell constant without a ``torque_policy`` column)."""
    if "torque_policy" not in table.frame.columns:
        return None
    return (table.grid("torque_policy") == "constant").astype(float)


def table_heatmaps(table) -> Figure:
    """c_AV, τ and the torque policy of every cell over speed x height, values printed.

    τ is left blank in the cells where the drive holds the speed (no torque is
    applied there); fallback cells are crossed out in red.
    """
    from matplotlib.colors import ListedColormap

    policy = _policy_grid(table)
    n = 2 if policy is None else 3
    fig = Figure(figsize=(5.0 * n, 4.6), layout="constrained")
    vc, ho_mm = np.asarray(table.vc_m_s, float), 1e3 * np.asarray(table.ho_m, float)
    bad = ~table.grid("feasible").astype(bool)
    annotate = vc.size * ho_mm.size <= ANNOTATED_CELLS_MAX
    size = max(4.0, min(8.0, 160.0 / max(vc.size, 2 * ho_mm.size)))
    tau = table.grid("tau_nm").astype(float)
    if policy is not None:
        tau = np.where(policy == 1.0, tau, np.nan)
    panels = [(table.grid("cav_ns_mm").astype(float), "c_AV (Ns/mm)", "viridis", "{:.2g}"),
              (tau, "τ (N m)", "plasma", "{:.2f}")]
    if policy is not None:
        panels.append((policy, "torque policy", ListedColormap(["#bbbbbb", "#3b75af"]), None))
    for k, (z, label, cmap, fmt) in enumerate(panels):
        ax = fig.add_subplot(1, n, k + 1)
        m = ax.pcolormesh(ho_mm, vc, np.ma.masked_invalid(z), shading="nearest", cmap=cmap,
                          **({"vmin": 0.0, "vmax": 1.0} if fmt is None else {}))
        if fmt is None:
            cb = fig.colorbar(m, ax=ax, ticks=[0.25, 0.75])
            cb.ax.set_yticklabels(["hold speed", "constant τ"])
        else:
            fig.colorbar(m, ax=ax, label=label)
            if annotate:
                _annotate(ax, ho_mm, vc, z, fmt, size)
        if bad.any():
            i, j = np.nonzero(bad)
            ax.scatter(ho_mm[j], vc[i], marker="x", color="red", s=30,
                       label=f"fallback cell ({int(bad.sum())} of {bad.size})")
            ax.legend(loc="upper left", fontsize=8, framealpha=0.9)
        ax.set_xlabel("obstacle height hO (mm)")
        ax.set_ylabel("speed vc (m/s)")
        title = {"c_AV (Ns/mm)": "c_AV chosen per cell",
                 "τ (N m)": "τ per cell (blank: hold speed)" if policy is not None
                 else "τ chosen per cell", "torque policy": "torque policy per cell"}[label]
        ax.set_title(title, fontsize=10)
        readable(ax)
    return fig


def pareto_cells(table) -> list[tuple[float, float]]:
    """Three cells: low, middle and high speed at low, middle and high height.

    Each is the feasible cell nearest (in breakpoint index) to the target; if
    no cell is feasible the targets themselves.
    """
    vc, ho = np.asarray(table.vc_m_s, float), np.asarray(table.ho_m, float)
    feas = table.grid("feasible").astype(bool)
    cells = []
    for fi, fj in ((0.1, 0.1), (0.5, 0.5), (0.9, 0.9)):
        ti, tj = fi * (vc.size - 1), fj * (ho.size - 1)
        ii, jj = np.nonzero(feas)
        if ii.size:
            k = int(np.argmin((ii - ti) ** 2 + (jj - tj) ** 2))
            i, j = int(ii[k]), int(jj[k])
        else:
            i, j = int(round(ti)), int(round(tj))
        if (float(vc[i]), float(ho[j])) not in cells:
            cells.append((float(vc[i]), float(ho[j])))
    return cells


def _text(v) -> str:
    return "" if v is None or (isinstance(v, float) and np.isnan(v)) else str(v)


def _cell_row(table, vc: float, ho: float):
    f = table.frame
    k = int(np.argmin(np.abs(f["vc_m_s"] - vc) + np.abs(f["ho_m"] - ho)))
    return f.iloc[k]


def pareto_choices(table, cells) -> list[dict]:
    """The table's choice in each ``(vc, hO)`` cell, as :func:`pareto_fronts` draws it.

    Each entry holds the cell's breakpoints, c_AV, τ (NaN where the drive holds
    the speed), policy, feasibility, binding constraints and fallback reason,
    and the starred point: ΔEc (J), |pitch rate at t2| (rad/s), CDWO (ms).
    """
    out = []
    for vc, ho in cells:
        row = _cell_row(table, vc, ho)
        policy = _text(row.get("torque_policy", "constant")) or "constant"
        out.append({
            "vc_m_s": float(row["vc_m_s"]), "ho_m": float(row["ho_m"]),
            "cav_ns_mm": float(row["cav_ns_mm"]),
            "tau_nm": float(row["tau_nm"]) if policy == "constant" else float("nan"),
            "torque_policy": policy, "feasible": bool(row["feasible"]),
            "binding": _text(row["binding"]) or "none", "reason": _text(row["reason"]),
            "delta_ec_j": float(row["delta_ec_j"]),
            "abs_pitch_rate_t2_rad_s": abs(float(row["pitch_rate_t2_rad_s"])),
            "cdwo_ms": 1e3 * float(row["cdwo_s"])})
    return out


def choice_status(choice: dict) -> str:
    """The panel title's words for a choice: chosen (binding constraints) or fallback (why)."""
    def words(key):
        return BINDING_WORDS.get(key.strip(), key.strip())

    if choice["feasible"]:
        binding = ", ".join(words(b) for b in choice["binding"].split(";"))
        return f"chosen, {words(choice['torque_policy'])}; binding: {binding}"
    why = ", ".join(words(r.split(":")[0]) for r in choice["reason"].split(";")
                    if ":" in r) or "no admissible setting"
    return f"fallback ({why})"


def _policy_set(fits, config, vc: float, ho: float):
    """The admissible points of both policies at a cell of a policy table (every
    constraint, the tip-over and crossing classifiers and the grip included), their
    non-dominated subset: (ΔEc, |pitch rate|, CDWO in ms, c_AV)."""
    from surrogate.optimise.policy import _PolicyCells, pitch_metric
    from surrogate.optimise.table import _Setup

    pc = _PolicyCells(fits, config, _Setup(fits, config))
    i = int(np.argmin(np.abs(config.grid.vc - vc)))
    e = pc.height(float(ho))
    parts = []
    for out, X, ok, n in ((e["oc"], pc.Xc, e["okc"], pc.n_c), (e["oh"], pc.Xh, e["okh"], pc.n_h)):
        s = slice(i * n, (i + 1) * n)
        m = ok[s]
        parts.append(np.column_stack([out["delta_ec_j"][s][m],
                                      np.abs(out[pitch_metric(fits)][s][m]),
                                      1e3 * out["cdwo_s"][s][m], X[s, 1][m]]))
    P = np.concatenate(parts)
    if P.size == 0:
        return P
    obj = P[:, :3] * np.array([1.0, 1.0, -1.0])
    return P[nondominated(obj)]


def _front_set(fits, config, vc: float, ho: float):
    """The ε-constraint Pareto set of a cell of a table of one policy: (ΔEc, |pitch
    rate|, CDWO in ms, c_AV); empty where no damping keeps the travel under the limit."""
    from surrogate.optimise.table import cell_problems

    p = cell_problems(fits, config, vc=[vc], ho=[ho])[0][0]
    S = p.feasible_set()
    if S.size == 0:
        return np.empty((0, 4))
    front = epsilon_front(p, objective_ranges(p, S), points=9)
    return np.column_stack([front.F[:, 0], front.F[:, 1], -1e3 * front.F[:, 2], front.X[:, 0]])


def pareto_fronts(fits, config, cells, table=None, points: int = 9) -> Figure:
    """The Pareto set of each ``(vc, hO)`` cell, two objective pairs per row.

    Colour: c_AV of the Pareto point; red star: the table's choice, read from
    ``table``, with its feasibility and binding constraints in the panel's
    title. For a table of torque policies the set is the non-dominated subset of
    the admissible points of both policies (every constraint of the table's
    optimiser: travel bound, crossing and tip-over probabilities, grip);
    otherwise the ε-constraint front of the cell's damping.
    """
    del points  # the ε-constraint front keeps nine points
    fig = Figure(figsize=(9.5, 3.0 * len(cells) + 0.4), layout="constrained")
    axes = np.array([[fig.add_subplot(len(cells), 2, 2 * r + c + 1) for c in range(2)]
                     for r in range(len(cells))])
    choices = pareto_choices(table, cells) if table is not None else [None] * len(cells)
    # a table of torque policies (its meta says so); a table of fits without torque data
    # holds speed everywhere and has its ε-constraint fronts
    policy = table is not None and isinstance(table.meta.get("torque_policy"), dict)
    for r, ((vc, ho), choice) in enumerate(zip(cells, choices, strict=True)):
        ax1, ax2 = axes[r]
        title = f"vc = {vc:g} m/s, hO = {1e3 * ho:.1f} mm"
        if choice is not None:
            title += f": {choice_status(choice)}"
        P = _policy_set(fits, config, vc, ho) if policy else _front_set(fits, config, vc, ho)
        ax1.set_ylabel("|pitch rate at t2| (rad/s)")
        ax2.set_ylabel("CDWO (ms)")
        if len(P):
            ax1.scatter(P[:, 0], P[:, 1], c=P[:, 3], cmap="viridis", s=18)
            sc = ax2.scatter(P[:, 0], P[:, 2], c=P[:, 3], cmap="viridis", s=18)
            fig.colorbar(sc, ax=ax2, label="c_AV (Ns/mm)")
        else:
            for ax in (ax1, ax2):
                ax.text(0.5, 0.92, "no admissible setting", transform=ax.transAxes,
                        ha="center", va="top", fontsize=9)
        if choice is not None:
            ax1.scatter([choice["delta_ec_j"]], [choice["abs_pitch_rate_t2_rad_s"]],
                        marker="*", s=160, color="red", label="the table's choice")
            ax2.scatter([choice["delta_ec_j"]], [choice["cdwo_ms"]], marker="*", s=160,
                        color="red")
            ax1.legend(fontsize=8)
        for ax in (ax1, ax2):
            ax.set_xlabel("ΔEc (J)")
            ax.grid(alpha=0.3)
            ax.set_title(title, fontsize=8)
            readable(ax)
            for t in ax.get_xticklabels():
                t.set_rotation(20)
    return fig


def _cells_with_tradeoffs(table, fits, config, n: int = 2):
    """The ``n`` cells (of a coarse scan) whose Pareto fronts have the most points."""
    from surrogate.optimise.table import cell_problems

    vc = table.vc_m_s[:: max(1, table.vc_m_s.size // 6)]
    ho = table.ho_m[:: max(1, table.ho_m.size // 5)]
    scored = []
    for row in cell_problems(fits, config, vc=vc, ho=ho):
        for p in row:
            S = p.feasible_set()
            if S.size:
                k = len(epsilon_front(p, objective_ranges(p, S), points=5).solutions)
                scored.append((-k, p.vc_m_s, p.ho_m))
    scored.sort()
    return [(v, h) for _, v, h in scored[:n]] or [(float(vc[0]), float(ho[0]))]


def write_figures(table, fits, config, out_dir, cells=None) -> list[Path]:
    """Write ``heatmaps.png`` and ``pareto_fronts.png`` into ``out_dir``."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    if cells is None:
        cells = _cells_with_tradeoffs(table, fits, config)
    paths = [out / "heatmaps.png", out / "pareto_fronts.png"]
    table_heatmaps(table).savefig(paths[0], dpi=120)
    pareto_fronts(fits, config, cells, table).savefig(paths[1], dpi=120)
    log.info("wrote %s", ", ".join(map(str, paths)))
    return paths
