"""The landing part of ``report.html``: the verdict, the tip-over maps, pitch against time,
the landing sweep (a table with a flight law)."""

from __future__ import annotations

import html
import math

from surrogate.report._markup import figure, fmt, table

#: Points of the pitch-against-time figures: one per band of the speeds that flew.
TRACED_POINTS = 3

_ARMS = {"table": "table (its decisions and its flight law)",
         "baseline": "baseline (maximum damping, hold speed, no law)",
         "law": "law (the baseline's decisions and the flight law)"}


def _pct(d) -> str:
    if not math.isfinite(d["fraction"]):
        return fmt(None)
    return f"{100 * d['fraction']:.1f} [{100 * d['lo']:.1f}, {100 * d['hi']:.1f}]"


def _stat(d, scale=1.0, digits=3) -> str:
    if not math.isfinite(d["value"]):
        return fmt(None)
    return (f"{scale * d['value']:.{digits}g} [{scale * d['lo']:.{digits}g}, "
            f"{scale * d['hi']:.{digits}g}] (n {d['n']})")


def verdict_tables(landing: dict) -> str:
    """The checks as pass/fail lines, then each arm's rates and landings with units."""
    ok = landing["pass"]
    head = (f"<p><b>Landing verdict: <span class=\"{'holds' if ok else 'contradicted'}\">"
            f"{'pass' if ok else 'FAIL'}</span></b> (flight law: "
            f"{html.escape(landing['flight_law'])}; 95 % intervals: Wilson for rates, "
            "bootstrap for means and medians).</p>")
    checks = table(["check", "measured", "required", "verdict"], [
        [html.escape(c["check"]), html.escape(c["measured"]), html.escape(c["required"]),
         f"<span class=\"{'holds' if c['pass'] else 'contradicted'}\">"
         f"{'pass' if c['pass'] else 'FAIL'}</span>"] for c in landing["checks"]], left=3)
    arms = landing["arms"]
    rows = [["tip-over rate (%)", *(_pct(a["tipped_over"]) for a in arms.values())],
            ["crossing rate (%)", *(_pct(a["crossed"]) for a in arms.values())],
            ["travel-overrun rate (%)", *(_pct(a["travel_overrun"]) for a in arms.values())],
            ["landings on wheels (%)", *(_pct(a["lands_on_wheels"]) for a in arms.values())],
            ["median |landing pitch| on wheels (deg)",
             *(_stat(a["abs_landing_pitch_median_deg"]) for a in arms.values())],
            ["mean |landing pitch| on wheels (deg)",
             *(_stat(a["abs_landing_pitch_mean_deg"]) for a in arms.values())],
            ["median peak touchdown vertical acceleration (m/s²)",
             *(_stat(a["touchdown_accel_peak_median_m_s2"]) for a in arms.values())],
            ["median peak touchdown vertical acceleration (g)",
             *(_stat(a["touchdown_accel_peak_median_g"]) for a in arms.values())],
            ["points that flew (%)", *(_pct(a["flew"]) for a in arms.values())],
            ["mean flight time of those (ms)",
             *(_stat(a["flight_mean_s"], 1e3) for a in arms.values())],
            ["mean time the flight law acted (ms)",
             *(_stat(a["flight_law_active_mean_s"], 1e3) for a in arms.values())]]
    fb = landing["fallback"]
    foot = (f"<p>Fallback cells of the table: {fb['n_fallback']} of {fb['n_cells']} "
            f"({100 * fb['fraction']:.1f} %).</p>")
    return head + checks + table(["quantity", *(_ARMS[a] for a in arms)], rows) + foot


def maps_figure(points) -> str:
    """The tip-over maps of the arms over vc × hO."""
    from surrogate._plotting import png
    from surrogate.verify.plots import tipover_maps

    arms = [a for a in ("table", "law", "baseline")
            if f"tipped_over{'' if a == 'table' else '_' + a}" in points]
    return figure(png(tipover_maps(points, arms)), "tip-over rate over speed and height",
                  f"Tip-over rate of the {len(points)} verification points over 4 x 4 bins of "
                  "speed and obstacle height, with the table and its flight law (left), with "
                  "the baseline's decisions and the law, and with the baseline and no law "
                  "(right); each cell prints its rate and its number of points.",
                  "Read where the law saves the vehicle (a cell lighter with the law than "
                  "without) and where neither the law nor the table's climb does.")


def pitch_figure(points, table_obj, sim_config, loop, cav_max_ns_mm) -> str:
    """Pitch against time of a few flying points, simulated for this report."""
    from surrogate._plotting import png
    from surrogate.verify.plots import pitch_time_figure
    from surrogate.verify.traces import flying_points, pitch_traces

    chosen = flying_points(points, TRACED_POINTS)
    if not chosen:
        return "<p>No verification point flew: no pitch-against-time figure.</p>"
    traces = pitch_traces(table_obj, sim_config, chosen, loop["detection_distance_m"],
                          loop["damper_time_constant_s"], cav_max_ns_mm)
    where = "; ".join(f"{v:.3g} m/s at {1e3 * h:.3g} mm" for v, h in chosen)
    rows = [[fmt(tr["vc_m_s"]), fmt(1e3 * tr["ho_m"]), arm, fmt(d["landing_pitch_deg"]),
             "yes" if d["tipped_over"] else "no", fmt(1e3 * (d["landing_s"] - d["takeoff_s"]))]
            for tr in traces for arm, d in tr["arms"].items()]
    return (figure(png(pitch_time_figure(traces)), "pitch against time, table and baseline",
                   f"Chassis pitch (nose-up positive) against time at {where}, one point per "
                   "band of the speeds at which the vehicle flew, simulated for this report "
                   "with the table and its flight law (Python twin, solid) and with the "
                   "baseline (dashed); triangles: take-off (up) and landing (down).",
                   "Read how much rotation the vehicle carries into the flight and how much "
                   "of it the law takes out before the landing.")
            + table(["vc (m/s)", "hO (mm)", "arm", "landing pitch (deg)", "tipped over",
                     "flight (ms)"], rows, left=0))


def sweep_part(landing: dict) -> str:
    """The landing sweep's figure and table (nothing without a sweep)."""
    rows = landing.get("sweep") or []
    notes = "".join(f"<p>{html.escape(n)}</p>" for n in landing.get("sweep_notes", []))
    if not rows:
        return notes
    from surrogate._plotting import png
    from surrogate.verify.plots import landing_sweep_figure

    body = [[html.escape(r["label"]), str(r["n"]), _pct(r["tipped_over"]),
             _pct(r["lands_on_wheels"]), _stat(r["abs_landing_pitch_median_deg"])]
            for r in rows]
    return (figure(png(landing_sweep_figure(rows)), "tip-over rate against the drive and the IMU",
                   f"Tip-over rate with the table and its flight law at the first "
                   f"{rows[0]['n']} verification points, with the nominal drive and IMU (top, "
                   "dashed line) and at each level of the landing sweep: the drive's no-load "
                   "speed and rotor inertia, the IMU's pitch-rate noise and latency; the law "
                   "keeps the motor line it was exported with (95 % Wilson intervals).",
                   "Read how much of the result the drive and the sensors allow: a level "
                   "whose interval lies right of the dashed line loses landings.")
            + table(["level", "points", "tip-over (%)", "on wheels (%)",
                     "median |landing pitch| (deg)"], body) + notes)


def _sim_config(ctx):
    from surrogate.sim.config import load_sim_config

    for path in (ctx.path("flight", "simulator.toml"), ctx.path("config", "simulator.toml")):
        if path.is_file():
            return load_sim_config(path)
    return load_sim_config(None)


def landing_parts(ctx, summary: dict) -> list[str]:
    """The landing part of the verify section (nothing for a table without a flight law)."""
    landing = summary.get("landing")
    if landing is None:
        return []
    import pandas as pd

    from surrogate.crossing_table import read_table

    parts = ["<h3>Landing on the wheels: the verdict</h3>", verdict_tables(landing)]
    points_csv = ctx.path("verify", "verify.csv")
    points = pd.read_csv(points_csv) if points_csv.is_file() else None
    if points is not None and len(points):
        parts += ["<h3>Tip-over over speed and height</h3>", maps_figure(points)]
        table_csv = ctx.path("optimise", "table.csv")
        if table_csv.is_file():
            parts += ["<h3>Pitch against time</h3>",
                      pitch_figure(points, read_table(table_csv), _sim_config(ctx),
                                   summary["loop"], landing["cav_max_ns_mm"])]
    sweep = sweep_part(landing)
    if sweep:
        parts += ["<h3>The landing against the drive and the sensors</h3>", sweep]
    return parts
