"""The trials, trends, table and closed-loop parts of ``report.html``."""

from __future__ import annotations

import html
from pathlib import Path

from surrogate.report._fits import read_fits
from surrogate.report._markup import figure, file_figure, fmt, table


def trends_table(dataset: Path) -> str:
    """The paper's trends beside the dataset: pairs of adjacent levels that agree."""

    from surrogate.doe import read_dataset
    from surrogate.report.trends import check_trends

    df = read_dataset(dataset)
    rows = []
    for r in check_trends(df):
        cls = r.verdict.split()[-1]
        rows.append([r.claim.section, html.escape(r.claim.text),
                     f"{r.agree} of {r.pairs}" + (f" ({r.ties} ties)" if r.ties else ""),
                     f'<span class="{cls}">{r.verdict}</span>'])
    return table(["paper §", "paper's claim", "pairs of adjacent levels that agree",
                  "our data"], rows, left=2)


def trial_figure(ctx) -> str:
    """The trials of the study's ``[report]`` table, simulated now, drawn and tabled."""
    from surrogate.sim import SimConfig, simulate
    from surrogate.sim.plots import plot_trials

    rep = ctx.study.report
    cfg = SimConfig.from_dict(ctx.study.simulator)
    ho = rep.trial_ho_wr * cfg.vehicle.wheel_radius_m
    results = [simulate(ho, rep.trial_vc_m_s, c, config=cfg) for c in rep.trial_cav_ns_mm]
    path = plot_trials(results, ctx.path("report", "trials.png"))
    rows = [[fmt(r.row["cav_ns_mm"]), r.row["status"], fmt(r.row["delta_ec_j"]),
             fmt(r.row["pitch_rate_t2_rad_s"]), fmt(1e3 * r.row["cdwo_s"]),
             fmt(1e3 * r.row["dxw_max_m"]), fmt(r.row["speed_loss_m_s"])] for r in results]
    cavs = ", ".join(f"{c:g}" for c in rep.trial_cav_ns_mm)
    return (file_figure(
                path, "speed, energy, pitch, acceleration, torque and wheel travel of the trials",
                f"Trials at hO = {1e3 * ho:.1f} mm, vc = {rep.trial_vc_m_s:g} m/s, c_AV = {cavs} "
                "Ns/mm, simulated for this report (dots: t1, t2, t3).",
                "Read the order of the curves at t2: ΔEc and the pitch rate should fall, CDWO "
                "and the wheel travel (bottom right, dashed: the 8/3 ΔL limit) grow as the "
                "damping falls, as in the paper's section 3.1.")
            + table(["c_AV (Ns/mm)", "status", "ΔEc (J)", "pitch rate t2 (rad/s)",
                     "CDWO (ms)", "Δx_w (mm)", "speed loss (m/s)"], rows, left=0))


def _optimise_config(ctx):
    from surrogate.optimise.config import OptimiseConfig, load_optimise_config

    resolved = ctx.path("config", "optimise.toml")
    if resolved.is_file():
        return load_optimise_config(resolved)
    return OptimiseConfig.from_dict(ctx.study.optimise)


def _choices_table(choices) -> str:
    """The choices a figure draws, one row per cell, each carrying its cell in ``data-``
    attributes so that a reader (or a test) can hold it against ``table.csv``."""
    from surrogate.optimise.plots import choice_status

    rows = []
    for c in choices:
        tau = fmt(c["tau_nm"], 3)
        rows.append(
            f'<tr class="choice" data-vc-m-s="{c["vc_m_s"]!r}" data-ho-m="{c["ho_m"]!r}" '
            f'data-cav-ns-mm="{c["cav_ns_mm"]!r}" data-feasible="{str(c["feasible"]).lower()}">'
            f'<td class="l">{fmt(c["vc_m_s"])}</td><td class="l">{fmt(1e3 * c["ho_m"])}</td>'
            f'<td>{fmt(c["cav_ns_mm"], 3)}</td><td>{tau}</td>'
            f'<td class="l">{html.escape(choice_status(c))}</td>'
            f'<td>{fmt(c["delta_ec_j"])}</td><td>{fmt(c["abs_pitch_rate_t2_rad_s"])}</td>'
            f'<td>{fmt(c["cdwo_ms"])}</td></tr>')
    head = "".join(f"<th>{h}</th>" for h in (
        "vc (m/s)", "hO (mm)", "c_AV (Ns/mm)", "τ (N m)", "the table's cell",
        "ΔEc (J)", "|pitch rate at t2| (rad/s)", "CDWO (ms)"))
    return f"<div class='scroll'><table class='choices'><tr>{head}</tr>{''.join(rows)}" \
           "</table></div>"


def table_figures(ctx) -> str:
    """Heatmaps of the table (values printed, τ blank where the drive holds the speed,
    the policy map) and the Pareto sets of a low, a middle and a high cell, the table's
    choice starred and listed under the figure."""
    from surrogate._plotting import png
    from surrogate.optimise import read_table
    from surrogate.optimise.plots import (
        pareto_cells,
        pareto_choices,
        pareto_fronts,
        table_heatmaps,
    )

    table_path, fits = ctx.path("optimise", "table.csv"), ctx.path("fit", "fits.json")
    if not (table_path.is_file() and fits.is_file()):
        return ""
    crossing = read_table(table_path)
    n_bad = int((~crossing.grid("feasible").astype(bool)).sum())
    policy = "torque_policy" in crossing.frame.columns
    parts = [figure(
        png(table_heatmaps(crossing)), "c_AV, torque and policy of every cell",
        f"The table: c_AV (left) and τ (middle) of each of its {crossing.frame.shape[0]} "
        "cells over speed and obstacle height, each cell printing its value"
        + ("; τ is blank where the drive holds the speed, and the right panel is the "
           "torque policy of each cell" if policy else "")
        + f"; red crosses: the {n_bad} cells that got the fallback.",
        "Read where the chosen damping changes with speed and height, where the table "
        "applies a torque, and how much of the table is fallback (no setting meets the "
        "constraints, or the cell lies beyond the speeds at which any trial of its height "
        "crossed).")]
    from surrogate.report.interactive import table_map

    parts.append("<p>The same table, interactive: hover a cell for its whole decision "
                 "(c_AV, policy and τ, P(tip-over), P(crossing), what binds or why it "
                 "falls back).</p>\n" + table_map(crossing))
    cells = pareto_cells(crossing)
    choices = pareto_choices(crossing, cells)
    where = "; ".join(f"{v:g} m/s at {1e3 * h:.1f} mm" for v, h in cells)
    kind = ("the non-dominated admissible settings of both policies (every constraint of "
            "the optimiser: travel bound, crossing and tip-over probabilities, grip)"
            if policy else "the ε-constraint Pareto set of the damping")
    parts.append(figure(
        png(pareto_fronts(read_fits(fits), _optimise_config(ctx), cells, crossing)),
        "Pareto sets of three cells",
        f"Pareto sets of three cells, low, middle and high in speed and height ({where}): "
        f"{kind}, ΔEc against the pitch rate (left) and against CDWO (right); colour: c_AV; "
        "red star: the table's choice, its feasibility and binding constraints in the "
        "panel's title and in the table below.",
        "A set that collapses to a few points means the objectives hardly conflict in "
        "that cell; a long set means the weights decide where the star sits; a star off "
        "the set is explained by its binding constraint (the baseline kept, a grip or "
        "tip-over bound)."))
    parts.append(_choices_table(choices))
    return "\n".join(parts)


def closed_loop_figures(ctx) -> str:
    """The verification points with the table against the baseline, and the sweep's figure."""
    import pandas as pd

    from surrogate._plotting import png
    from surrogate.report.figures import closed_loop

    parts = []
    points = ctx.path("verify", "verify.csv")
    if points.is_file():
        df = pd.read_csv(points)
        parts.append(figure(
            png(closed_loop(df)), "closed-loop metrics with the table against the baseline",
            f"Each of the {len(df)} verification points: ΔEc, the magnitude of the pitch rate "
            "at t2 and CDWO with the table (vertical) against the paper's baseline "
            "(horizontal); colour: height.",
            "Points below the dashed diagonal in the first two panels, above it in the "
            "third, are points where the table does better."))
    parts.append(file_figure(
        ctx.path("verify", "verify_sweep.png"), "improvement against noise and damper lag",
        "Improvement over the baseline against measurement noise and damper lag "
        "(95 % intervals).",
        "Read how fast the improvement falls as the measurement of hO and vc gets noisier "
        "and the damper slower."))
    return "\n".join(parts)


def labelled_csv(path: Path, limit: int = 60) -> str:
    """A CSV file as a table, its columns and categorical values in words with units.

    Nothing if there is no such file; a note counts the rows past ``limit``.
    """
    import pandas as pd

    from surrogate.report._labels import human, human_value

    if not path.is_file():
        return ""
    df = pd.read_csv(path)
    if df.empty:
        return ""

    def cell(v):
        if isinstance(v, str) or str(v) in ("True", "False"):
            return html.escape(human_value(str(v)))
        try:
            return fmt(float(v))
        except (TypeError, ValueError):
            return fmt(v)

    body = [[cell(v) for v in row] for row in df.head(limit).itertuples(index=False)]
    extra = len(df) - limit
    more = f"<p>… {extra} more rows in {path.name}</p>" if extra > 0 else ""
    return table([human(c) for c in df.columns], body) + more
