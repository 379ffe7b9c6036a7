"""CPU seconds per simulated trial: Table 1's trials and the torque campaign's.

Prints the median and the mean process CPU time of a seeded sample of trials
of each design (one process, so the figure does not depend on the load of
other processes), and the projected CPU time of the main job's DoE.

    python benchmarks/bench_trial_cpu.py [N_PER_DESIGN]
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

from surrogate.doe import load_design
from surrogate.sim import simulate_row

ROOT = Path(__file__).resolve().parents[1]


def cpu_per_trial(design, n: int) -> list:
    trials = design.trials()
    step = max(1, len(trials) // n)
    out = []
    for trial in trials[::step][:n]:
        t0 = time.process_time()
        simulate_row(trial, design.config)
        out.append(time.process_time() - t0)
    return out


def main(n: int = 12) -> None:
    total = 0.0
    for ref in ("paper", ROOT / "studies/designs/heldout.toml",
                ROOT / "studies/designs/torque_campaign.toml"):
        d = load_design(str(ref))
        t = cpu_per_trial(d, n)
        mean = statistics.fmean(t)
        total += mean * len(d)
        print(f"{d.name:16s} trials {len(d):4d}  CPU s/trial median {statistics.median(t):.3f} "
              f"mean {mean:.3f} (sample {len(t)})")
    print(f"main job DoE: projected {total:.0f} CPU s, {total / 2:.0f} s on 2 workers")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 12)
