"""The report's "Are the intervals right?" section: the coverage of the surrogates' 95 %
intervals on the held-out set and at the closed-loop points, and the models the decisions
use (``fits.decision_table()``, when the fits have it)."""

from __future__ import annotations

import html
import json
import math

from surrogate.checks import COVERAGE_MIN_POINTS as _MIN_POINTS
from surrogate.checks import COVERAGE_RANGE as _RANGE
from surrogate.report._labels import human
from surrogate.report._markup import MISSING, fmt, table

__all__ = ["intervals_body"]

_OVERALL = "all heights"


def _cell(cov, lo, hi, n) -> str:
    """A coverage in per cent with its interval and n, marked where outside 90-99 %."""
    if not (isinstance(cov, (int, float)) and math.isfinite(cov)) or not n:
        return MISSING
    text = f"{100 * cov:.1f} % [{100 * lo:.1f}, {100 * hi:.1f}] (n {int(n)})"
    if n >= _MIN_POINTS and not _RANGE[0] <= cov <= _RANGE[1]:
        return f'<span class="contradicted">{text}, outside 90–99 %</span>'
    return text


def _closed_loop(summary) -> tuple[dict, str | None]:
    """``{(metric, band): cell}`` of the closed-loop coverage, and its interval kind."""
    cov = (summary or {}).get("interval_coverage")
    if not cov:
        return {}, None
    out = {}
    for band, per in [(_OVERALL, cov["metrics"]), *cov["by_band"].items()]:
        for m, d in per.items():
            out[(m, band)] = _cell(d["coverage"], d["coverage_lo"], d["coverage_hi"], d["n"])
    return out, cov["kind"]


def _band_name(lo, hi, wr) -> str:
    if not math.isfinite(lo):
        return _OVERALL
    if lo == hi:
        return f"{100 * lo / wr:.0f} % wr"
    return f"{100 * lo / wr:.0f}-{100 * hi / wr:.0f} % wr"


def _heldout(path, wr) -> tuple[dict, str | None]:
    """``{(metric, band): cell}`` of the held-out coverage (``validation.csv``), its kind."""
    import pandas as pd

    if not path.is_file():
        return {}, None
    df = pd.read_csv(path)
    if "coverage95_lo" not in df:
        return {}, None
    out = {}
    for r in df.itertuples():
        out[(r.metric, _band_name(float(r.ho_low_m), float(r.ho_high_m), wr))] = _cell(
            r.coverage95, r.coverage95_lo, r.coverage95_hi, r.n)
    kinds = sorted(set(df["interval_kind"].astype(str)))
    return out, ", ".join(kinds)


def _decisions(fits_path) -> str:
    """The table of ``fits.decision_table()``; empty without it."""
    if not fits_path.is_file():
        return ""
    from surrogate.report._fits import read_fits

    get = getattr(read_fits(fits_path), "decision_table", None)
    if get is None:
        return ""
    frame = get()
    if frame is None or not len(frame):
        return ""
    rows = [[html.escape(human(str(v))) if i == 0 else
             (fmt(v) if isinstance(v, float) else html.escape(str(v)))
             for i, v in enumerate(r)] for r in frame.itertuples(index=False)]
    return "\n".join([
        "<h3>Which model the decisions use</h3>",
        "<p>The model of each metric chosen by cross-validation, with its cross-validated "
        "errors.</p>", table([human(str(c)) for c in frame.columns], rows)])


def intervals_body(ctx) -> str:
    """The section's HTML; empty when the run has neither coverage nor a decision table."""
    from surrogate.sim import SimConfig

    sp = ctx.path("verify", "verify.summary.json")
    loop, k_loop = _closed_loop(json.loads(sp.read_text()) if sp.is_file() else None)
    wr = SimConfig.from_dict(ctx.study.simulator).vehicle.wheel_radius_m
    held, k_held = _heldout(ctx.path("fit", "validation.csv"), wr)
    parts = []
    if loop or held:
        keys = list(dict.fromkeys([*held, *loop]))
        cols = [(t, d) for t, d in (("held-out trials", held), ("closed-loop points", loop))
                if d]  # a column per source the run has
        rows = [[html.escape(human(m)), html.escape(b), *(d.get((m, b), MISSING)
                                                          for _, d in cols)] for m, b in keys]
        kinds = "; ".join(f"{w}: {k}" for w, k in (("held-out", k_held),
                                                    ("closed loop", k_loop)) if k)
        parts += [
            "<p>The share of the outcomes inside the surrogates' 95 % prediction interval "
            f"({html.escape(kinds)}), with its Wilson 95 % interval. A right interval "
            "covers about 95 %; under 90 % it is too narrow (the table's robust rules "
            "trust the surrogates too much), over 99 % too wide (they give away gain). "
            "Marked: outside 90–99 % with at least 20 points.</p>",
            table(["metric", "heights", *(t for t, _ in cols)], rows, left=2)]
    return "\n".join([*parts, _decisions(ctx.path("fit", "fits.json"))]).strip()
