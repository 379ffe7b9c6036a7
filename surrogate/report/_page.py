"""``report.html``: the page, its sections in order."""

from __future__ import annotations

import html
import json
from dataclasses import dataclass
from pathlib import Path

from surrogate._atomic import write_text
from surrogate.report import _fits, _landing, _sections
from surrogate.report._markup import CSS, csv_table, flatten, fmt, table


@dataclass(frozen=True)
class _Run:
    """The study and the run directory whose outputs a report shows."""

    study: object
    run_dir: Path

    def path(self, *parts: str) -> Path:
        """A path inside the run directory."""
        return self.run_dir.joinpath(*parts)


def _fit_parts(ctx) -> list[str]:
    fits = ctx.path("fit", "fits.json")
    return ["<h2>Response surfaces (Figure 9)</h2>",
            _fits.surface_figures(ctx),
            "<h3>Model selection</h3>", _fits.selection_table(fits),
            "<h3>Between heights: leave-one-height-out</h3>", _fits.between_heights_table(fits),
            "<h3>Crossing and tip-over classifiers</h3>", _fits.outcome_table(fits),
            "<h3>Coefficients per obstacle height (paper notation)</h3>",
            _fits.coefficient_tables(fits)]


def _verify_parts(ctx) -> list[str]:
    summary = ctx.path("verify", "verify.summary.json")
    text, landing = "", []
    if summary.is_file():
        data = json.loads(summary.read_text())
        landing = _landing.landing_parts(ctx, data)
        flat = flatten({k: v for k, v in data.items() if k != "landing"})
        text = table(["summary", "value"], [[html.escape(k), fmt(v)] for k, v in flat])
    return ["<h2>Closed-loop verification</h2>", *landing,
            "<p>Each point is simulated in closed loop with the table (c_AV at its "
            "maximum until the obstacle is detected, then the table's c_AV and torque "
            "policy from the measured hO and vc, the damper following with a "
            "first-order lag) and with the paper's baseline (maximum damping, "
            "hold-speed torque). Intervals are 95 %: Wilson for fractions, bootstrap "
            "for means.</p>", text, _sections.closed_loop_figures(ctx),
            csv_table(ctx.path("verify", "verify.csv"))]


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
    from surrogate import __version__

    ctx = _Run(study, Path(run_dir))
    s = study
    name = html.escape(s.study.name)
    parts = [f"<!doctype html><html><head><meta charset='utf-8'><title>{name}"
             f"</title><style>{CSS}</style></head><body>",
             f"<h1>Study {html.escape(s.study.name)}</h1>",
             f"<p>{html.escape(s.study.description)}</p>",
             f"<p>surrogate {html.escape(__version__)}; resolved configuration in "
             "<code>config/study.toml</code>; stage inputs, outputs and timings in "
             "<code>manifest.json</code>.</p>",
             f"<h2>Trials in the manner of Figures 5–8 (hO = {s.report.trial_ho_wr:g} wr, "
             f"vc = {s.report.trial_vc_m_s:g} m/s)</h2>", _sections.trial_figure(ctx),
             "<h2>The paper's trends beside our data</h2>",
             _sections.trends_table(ctx.path("doe", "dataset.csv")),
             *_fit_parts(ctx)]
    if s.doe.heldout:
        parts += ["<h3>Validation on the held-out set</h3>",
                  csv_table(ctx.path("fit", "validation.csv"))]
    parts += ["<h2>Optimal tables</h2>",
              _sections.table_figures(ctx),
              csv_table(ctx.path("optimise", "table.csv"), limit=40)]
    if s.verify.points > 0:
        parts += _verify_parts(ctx)
    parts.append("</body></html>")
    return write_text(ctx.path("report.html"), "\n".join(parts))
