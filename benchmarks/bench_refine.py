"""Error and coverage against trials spent, per refinement round, and a round's cost.

Reads RUN_DIR/refine/rounds.csv (written by ``surrogate refine`` or ``surrogate run``
on a study with [refine]) and prints one line per round and the median wall time of a
round::

    python benchmarks/bench_refine.py runs/refine_quick
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import pandas as pd


def summarise(run_dir) -> list[str]:
    """The lines printed for the run directory ``run_dir``."""
    rounds = pd.read_csv(Path(run_dir) / "refine" / "rounds.csv")
    err = [c for c in rounds.columns if c.startswith("error_")]
    cov = [c for c in rounds.columns if c.startswith("coverage_")]
    head = ["round", "trials"] + [c.removeprefix("error_") for c in err] + \
        [f"cov {c.removeprefix('coverage_')}" for c in cov] + ["tip-over", "seconds"]
    lines = ["  ".join(f"{h:>12s}" for h in head)]
    for _, r in rounds.iterrows():
        cells = [f"{int(r['round']):12d}", f"{int(r['trials_spent']):12d}"]
        cells += [f"{100 * r[c]:11.1f}%" for c in err + cov]
        cells += [f"{r['tip_over_rate']:12.3f}", f"{r['seconds']:12.1f}"]
        lines.append("  ".join(cells))
    spent = rounds[rounds["round"] > 0]
    if len(spent):
        lines.append(f"median cost of a round: {spent['seconds'].median():.1f} s "
                     f"({spent['trials_round'].median():.0f} trials)")
    return lines


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dir", help="a run directory with refine/rounds.csv")
    args = parser.parse_args(argv)
    sys.stdout.write("\n".join(summarise(args.run_dir)) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
