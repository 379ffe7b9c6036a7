"""The verification's report: per-point results, the summary, the sweep, as text.

With a table that carries a flight law, ``summary["landing"]`` holds the landing
verdict (:mod:`surrogate.verify.landing`): the checks, each arm's statistics and
the landing sweep; :meth:`VerifyReport.text` prints it first.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import pandas as pd

__all__ = ["VerifyReport"]


@dataclass
class VerifyReport:
    """Per-point results (``points``), the summary (``summary``), the sweep (``sweep``)."""

    points: pd.DataFrame
    summary: dict
    sweep: pd.DataFrame = field(default_factory=pd.DataFrame)
    notes: list = field(default_factory=list)

    @property
    def landing_pass(self) -> bool | None:
        """Whether every landing check passed (None: the table has no flight law)."""
        land = self.summary.get("landing")
        return None if land is None else bool(land["pass"])

    @property
    def no_worse_fraction(self) -> float:
        return self.summary["no_worse"]["fraction"]

    def gate_line(self, fail_under: float) -> str:
        """One line: the fraction no worse than the baseline, its bound, pass or fail."""
        d = self.summary["no_worse"]
        verdict = "pass" if d["fraction"] >= fail_under else "FAIL"
        return (f"no worse than the baseline at {100 * d['fraction']:.1f}% of {d['n']} points "
                f"(95% lower bound {100 * d['lo']:.1f}%), required {100 * fail_under:.1f}%: "
                f"{verdict}")

    def text(self) -> str:
        s = self.summary
        lo = s["loop"]
        lines = [f"{s['n_points']} points (seed {s['seed']}), {s['n_failed']} failed simulations; "
                 f"lookup {s['lookup']}; detection {lo['detection_distance_m']:g} m, damper lag "
                 f"{lo['damper_time_constant_s']:g} s, noise sigma hO {lo['sigma_ho_m']:g} m, "
                 f"vc {lo['sigma_vc_m_s']:g} m/s"]
        d = s["no_worse"]
        lines.append(f"  no worse than the baseline on the table's objective ({s['objective']}): "
                     f"{100 * d['fraction']:.1f}% [{100 * d['lo']:.1f}, {100 * d['hi']:.1f}]; "
                     f"mean score improvement {d['mean_improvement']:+.4g} "
                     f"[{d['mean_improvement_lo']:+.4g}, {d['mean_improvement_hi']:+.4g}]")
        for k, d in s["improvement"].items():
            lines.append(f"  {k:26s} improvement mean {d['mean']:+.4g} [{d['lo']:+.4g}, "
                         f"{d['hi']:+.4g}], median {d['median']:+.4g}, improved at "
                         f"{100 * d['fraction_improved']:.0f}%")
        if "landing" in s:
            from surrogate.verify.landing import landing_lines

            lines.append(f"  flight law: {s['landing']['flight_law']}")
            lines += landing_lines(s["landing"])
        for k, d in s["rates"].items():
            t, b = d["table"], d["baseline"]
            law = "" if "law" not in d else (
                f", law {100 * d['law']['fraction']:.1f}% [{100 * d['law']['lo']:.1f}, "
                f"{100 * d['law']['hi']:.1f}]")
            lines.append(f"  {k:26s} table {100 * t['fraction']:.1f}% [{100 * t['lo']:.1f}, "
                         f"{100 * t['hi']:.1f}], baseline {100 * b['fraction']:.1f}% "
                         f"[{100 * b['lo']:.1f}, {100 * b['hi']:.1f}]{law}")
        for k, d in s["prediction_error"].items():
            lines.append(f"  prediction error {k:22s} mean {d['mean']:+.4g} [{d['lo']:+.4g}, "
                         f"{d['hi']:+.4g}], mean abs {d['mean_abs']:.4g}, rel. mean abs "
                         f"{100 * d['rel_mean_abs']:.1f}% [{100 * d['rel_mean_abs_lo']:.1f}, "
                         f"{100 * d['rel_mean_abs_hi']:.1f}], n {d['n']}")
        for band, d in (s.get("prediction_error_by_band") or {}).items():
            errs = ", ".join(f"{m} {100 * v:.1f}%" for m, v in d.items()
                             if m != "n" and math.isfinite(v))
            lines.append(f"  rel. mean abs prediction error at {band} (n {d['n']}): {errs}")
        if s.get("interval_coverage"):
            from surrogate.verify.coverage import coverage_lines

            lines += coverage_lines(s["interval_coverage"])
        return "\n".join(lines)
