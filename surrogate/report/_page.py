"""``report.html``: the verdict first, the contents, the sections, the folded appendix.

The page is the Jinja2 template ``templates/report.html.j2``; the sections'
bodies come from the modules beside this one. Every figure is embedded, so the
page is one file that works offline.
"""

from __future__ import annotations

import html
import json
from dataclasses import dataclass
from pathlib import Path

from surrogate._atomic import write_text
from surrogate.report import _fits, _intervals, _landing, _sections
from surrogate.report._markup import CSS, fmt, table

TEMPLATES = Path(__file__).with_name("templates")


@dataclass(frozen=True)
class _Run:
    """The study and the run directory whose outputs a report shows."""

    study: object
    run_dir: Path

    def path(self, *parts: str) -> Path:
        """A path inside the run directory."""
        return self.run_dir.joinpath(*parts)


@dataclass(frozen=True)
class Section:
    """One section of the page: its anchor, title, body (HTML) and whether it is folded."""

    id: str
    title: str
    body: str
    folded: bool = False
    summary: str = ""


def _fit_body(ctx) -> str:
    fits = ctx.path("fit", "fits.json")
    return "\n".join([_fits.surface_figures(ctx),
                      "<h3>Model selection</h3>", _fits.selection_table(fits),
                      "<h3>Between heights: leave-one-height-out</h3>",
                      _fits.between_heights_table(fits),
                      "<h3>Crossing and tip-over classifiers</h3>", _fits.outcome_table(fits)])


def _summary_tables(data: dict) -> str:
    """The closed-loop summary's prediction errors and noise/lag sweep, labelled."""
    from surrogate.report._labels import human
    from surrogate.report._verdict import pct

    out = []
    err = data.get("prediction_error") or {}
    if err:
        rows = [[html.escape(human(k)), f"{fmt(e['mean'])} [{fmt(e['lo'])}, {fmt(e['hi'])}]",
                 fmt(e["mean_abs"]), pct(e["rel_mean_abs"], e["rel_mean_abs_lo"],
                                         e["rel_mean_abs_hi"]), str(e["n"])]
                for k, e in err.items()]
        out += ["<h3>Prediction error of the surrogates at the verification points</h3>",
                table(["metric", "mean error (simulated − predicted) [95 %]", "mean |error|",
                       "mean relative |error|", "n"], rows)]
    sweep = data.get("sweep") or []
    if sweep:
        rows = [[str(r["level"]), html.escape(str(r["kind"])), str(r["n"]),
                 fmt(1e3 * r["sigma_ho_m"]), fmt(r["sigma_vc_m_s"]),
                 fmt(1e3 * r["damper_time_constant_s"]),
                 pct(r["no_worse"], r["no_worse_lo"], r["no_worse_hi"]),
                 f"{fmt(r['improvement_score'])} [{fmt(r['improvement_score_lo'])}, "
                 f"{fmt(r['improvement_score_hi'])}]"] for r in sweep]
        out += ["<h3>Against measurement noise and damper lag</h3>",
                table(["level", "kind", "points", "σ hO (mm)", "σ vc (m/s)",
                       "damper lag (ms)", "no worse than the baseline",
                       "improvement of the score"], rows)]
    return "\n".join(out)


def _verify_parts(ctx) -> list[str]:
    summary = ctx.path("verify", "verify.summary.json")
    text, landing = "", []
    if summary.is_file():
        data = json.loads(summary.read_text())
        landing = _landing.landing_parts(ctx, data)
        text = _summary_tables(data)
    return [*landing,
            "<p>Each point is simulated in closed loop with the table (c_AV at its "
            "maximum until the obstacle is detected, then the table's c_AV and torque "
            "policy from the measured hO and vc, the damper following with a "
            "first-order lag) and with the paper's baseline (maximum damping, "
            "hold-speed torque). Intervals are 95 %: Wilson for fractions, bootstrap "
            "for means.</p>", _sections.closed_loop_figures(ctx), text]


def _verdict(ctx) -> dict:
    import pandas as pd

    from surrogate.paper import CAV_MAX_NS_MM
    from surrogate.report._verdict import verdict

    sp, pp = ctx.path("verify", "verify.summary.json"), ctx.path("verify", "verify.csv")
    tp = ctx.path("optimise", "table.csv")
    frame = pd.read_csv(tp) if tp.is_file() else None
    if not sp.is_file():
        from surrogate.report._verdict import fallback_counts

        return {"gate": None, "lead": [], "gains": [], "safety": [],
                "fallback": fallback_counts(frame) if frame is not None else None}
    summary = json.loads(sp.read_text())
    points = pd.read_csv(pp) if pp.is_file() else None
    cav_max = CAV_MAX_NS_MM
    if points is not None and "cav_baseline_ns_mm" in points and len(points):
        cav_max = float(points["cav_baseline_ns_mm"].iloc[0])
    return verdict(summary, points, frame, cav_max)


def _refine_body(ctx) -> str:
    """The refinement rounds' figure and table (``refine/``), or nothing without them."""
    rounds = ctx.path("refine", "rounds.csv")
    if getattr(ctx.study, "refine", None) is None or not rounds.is_file():
        return ""
    from surrogate.report._markup import csv_table, file_figure

    return "\n".join([
        "<p>Each round adds trials where the last closed loop was wrong, refits, "
        "re-optimises and verifies on new points (round 0: the main job). Error: mean "
        "absolute closed-loop error over the mean absolute simulated value; coverage: the "
        "share of outcomes inside the 95 % intervals, calibrated on the closed loops "
        "before the round.</p>",
        file_figure(ctx.path("refine", "refine.png"), "error and coverage per round",
                    "Error and coverage against trials spent",
                    "Read: lines falling with trials spent are surrogates learning; "
                    "coverage should sit between 90 and 99 %."),
        csv_table(rounds)])


def _sections_of(ctx) -> list[Section]:
    s = ctx.study
    out = [Section("table", "The optimal table", _sections.table_figures(ctx))]
    if s.verify.points > 0:
        out.append(Section("verification", "Closed-loop verification",
                           "\n".join(_verify_parts(ctx))))
    out += [Section("surfaces", "Response surfaces (Figure 9)", _fit_body(ctx)),
            Section("trials", f"Trials in the manner of Figures 5–8 (hO = "
                              f"{s.report.trial_ho_wr:g} wr, vc = {s.report.trial_vc_m_s:g} "
                              "m/s)", _sections.trial_figure(ctx)),
            Section("trends", "The paper's trends beside our data",
                    _sections.trends_table(ctx.path("doe", "dataset.csv")))]
    if s.doe.heldout:
        out.append(Section("validation", "Validation on the held-out set",
                           _sections.labelled_csv(ctx.path("fit", "validation.csv"))))
    intervals = _intervals.intervals_body(ctx)
    if intervals:
        out.append(Section("intervals", "Are the intervals right?", intervals))
    refine = _refine_body(ctx)
    if refine:
        out.append(Section("refine", "Refinement: error and coverage per round", refine))
    out += [Section("coefficients", "Coefficients per obstacle height (paper notation)",
                    _fits.coefficient_tables(ctx.path("fit", "fits.json")), folded=True,
                    summary="Every fit's coefficients with their 95 % intervals"),
            Section("table-rows", "Every cell of the table",
                    _sections.labelled_csv(ctx.path("optimise", "table.csv"), limit=2000),
                    folded=True, summary="The rows of table.csv, labelled")]
    if s.verify.points > 0:
        out.append(Section("points", "Every verification point",
                           _sections.labelled_csv(ctx.path("verify", "verify.csv"),
                                                  limit=2000),
                           folded=True, summary="The rows of verify.csv, labelled"))
    return out


def render_report(study, run_dir) -> Path:
    """Write ``report.html`` in ``run_dir`` from the stages' outputs there.

    Parameters
    ----------
    study : Study
        The study whose run it is (its ``study``, ``doe``, ``verify``, ``report``,
        ``simulator`` and ``optimise`` sections are read).
    run_dir : str or Path
        The run directory.

    Returns
    -------
    Path
        The report file.
    """
    import jinja2
    from markupsafe import Markup

    from surrogate import __version__

    ctx = _Run(study, Path(run_dir))
    env = jinja2.Environment(loader=jinja2.FileSystemLoader(TEMPLATES), autoescape=True,
                             undefined=jinja2.StrictUndefined)
    sections = [Section(x.id, x.title, Markup(x.body), x.folded,
                        x.summary) for x in _sections_of(ctx)]
    page = env.get_template("report.html.j2").render(
        name=study.study.name, description=study.study.description, version=__version__,
        css=Markup(CSS), v=_verdict(ctx), sections=sections)
    return write_text(ctx.path("report.html"), page)

