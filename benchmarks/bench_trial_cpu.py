"""CPU seconds per simulated trial: Table 1's trials and the torque campaign's.

Prints the median and the mean process CPU time of a seeded sample of trials
of each design (one process, so the figure does not depend on the load of
other processes), the median CPU time per step, and the projected CPU time of
the main job's DoE.

    python benchmarks/bench_trial_cpu.py [N_PER_DESIGN]

The mean of a 12-trial sample follows the few long runs in it (a 3 s run to
``max_time_s`` is 6 % of the torque campaign's sample and 40 % of its CPU), so
compare two commits by the cost per step and by the steps of the whole designs
(the ``n_steps`` column of ``data/``), not by the projection alone.
The motor line and the rotor's inertia against commit ff61883 (before them), this
machine, back to back, three alternating rounds of 12 trials per design (PYTHONPATH
set to each commit), medians: projected 182 against 187 CPU s (+2.7 %; 197 s,
+8 %, with the slip computed in a Python loop, commit 63570fd); CPU per step
31.0 / 30.3 / 30.6 us against 32.9 / 31.3 / 31.0 us (paper / held-out / torque
campaign; single rounds vary by 10 %). The samples have 5.8 % more, 5.3 % fewer
and 2.5 % more steps than before; the whole designs (``data/``, 473 trials) 1.8 %
fewer (5.30 M against 5.40 M). The step loop alone, with a reused client (11 runs
of three trials, two alternating rounds): 28.5 against 28.0 us per step (+1.6 %);
the metrics 2.4 against 1.3 ms per trial (+0.6 % of a trial).
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

from surrogate.doe import load_design
from surrogate.sim import simulate_row

ROOT = Path(__file__).resolve().parents[1]


def cpu_per_trial(design, n: int) -> tuple[list, list]:
    """CPU seconds and steps of every ``len // n``-th trial of ``design``, ``n`` of them."""
    trials = design.trials()
    step = max(1, len(trials) // n)
    cpu, steps = [], []
    for trial in trials[::step][:n]:
        t0 = time.process_time()
        row = simulate_row(trial, design.config)
        cpu.append(time.process_time() - t0)
        steps.append(max(int(row["n_steps"]), 1))
    return cpu, steps


def main(n: int = 12) -> None:
    total = 0.0
    for ref in ("paper", ROOT / "studies/designs/heldout.toml",
                ROOT / "studies/designs/torque_campaign.toml"):
        d = load_design(str(ref))
        t, steps = cpu_per_trial(d, n)
        mean = statistics.fmean(t)
        total += mean * len(d)
        per_step = statistics.median(c / s * 1e6 for c, s in zip(t, steps, strict=True))
        print(f"{d.name:16s} trials {len(d):4d}  CPU s/trial median {statistics.median(t):.3f} "
              f"mean {mean:.3f} (sample {len(t)}, {sum(steps)} steps)  "
              f"CPU us/step median {per_step:.1f}")
    print(f"main job DoE: projected {total:.0f} CPU s, {total / 2:.0f} s on 2 workers")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 12)
