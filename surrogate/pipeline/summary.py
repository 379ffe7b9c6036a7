"""What a run produced, in a few lines: the verdict, the table's cells, the files to open.

:func:`run_summary` reads the run directory (so that a run whose stages were all
skipped says the same as the run that made them): the closed-loop check's
summary (``verify/verify.summary.json``), the table (``optimise/table.csv``),
the export stage's files as the manifest lists them, and the report.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

__all__ = ["run_summary", "verdict_line", "cells_line"]


def verdict_line(summary: dict) -> str:
    """The closed-loop verdict of a verify summary in one line.

    Examples
    --------
    >>> s = {"n_points": 40, "no_worse": {"fraction": 0.95, "lo": 0.83, "hi": 0.99, "n": 40}}
    >>> verdict_line(s)
    'verdict: no worse than the baseline at 95.0 % of 40 points (95 % interval 83.0-99.0 %)'
    >>> s["landing"] = {"pass": False, "checks": [{"check": "tip-over", "pass": False},
    ...                                           {"check": "crossed", "pass": True}]}
    >>> verdict_line(s).split("; ", 1)[1]
    'landing FAIL (1 of 2 checks pass; failing: tip-over)'
    """
    d = summary["no_worse"]
    line = (f"verdict: no worse than the baseline at {100 * d['fraction']:.1f} % of {d['n']} "
            f"points (95 % interval {100 * d['lo']:.1f}-{100 * d['hi']:.1f} %)")
    land = summary.get("landing")
    if land is not None:
        checks = land.get("checks", [])
        passed = [c for c in checks if c["pass"]]
        failing = [c["check"] for c in checks if not c["pass"]]
        line += (f"; landing {'pass' if land.get('pass') else 'FAIL'} ({len(passed)} of "
                 f"{len(checks)} checks pass" + (f"; failing: {', '.join(failing)})"
                                                  if failing else ")"))
    return line


def cells_line(feasible_flags) -> str:
    """The table's cell counts: feasible, and holding the fallback.

    Examples
    --------
    >>> cells_line([True, True, False])
    'table: 3 cells, 2 feasible, 1 fallback (no admissible point)'
    """
    n = len(feasible_flags)
    feasible = sum(1 for f in feasible_flags if f)
    return (f"table: {n} cells, {feasible} feasible, {n - feasible} fallback "
            "(no admissible point)")


def run_summary(run_dir, manifest: dict | None = None) -> list[str]:
    """The end-of-run lines of the run directory ``run_dir``.

    Parameters
    ----------
    run_dir : str or Path
    manifest : dict, optional
        The run's manifest (default: read ``manifest.json``).

    Returns
    -------
    list of str
        The verdict (when the closed-loop check ran), the table's cells (when
        there is a table), the exports and the report (when written).
    """
    run_dir = Path(run_dir)
    if manifest is None:
        path = run_dir / "manifest.json"
        manifest = json.loads(path.read_text()) if path.is_file() else {"stages": {}}
    lines = []
    verify = run_dir / "verify" / "verify.summary.json"
    if verify.is_file():
        lines.append(verdict_line(json.loads(verify.read_text())))
    table = run_dir / "optimise" / "table.csv"
    if table.is_file():  # read without pandas: a rerun that skips every stage stays fast
        with open(table, newline="") as fh:
            flags = [row["feasible"].strip().lower() in ("true", "1")
                     for row in csv.DictReader(fh)]
        lines.append(cells_line(flags))
    exports = sorted(manifest.get("stages", {}).get("export", {}).get("files") or ())
    if exports:
        lines.append(f"exports ({len(exports)} files in {run_dir / 'export'}): "
                     + ", ".join(Path(f).name for f in exports))
    report = run_dir / "report.html"
    if report.is_file():
        lines.append(f"report: {report}")
    return lines
