"""Wall time of the paper campaign (125 trials) on 1 and 2 local workers and on Dask.

Run: python benchmarks/bench_doe.py [--repeats N] [--design DESIGN]
Each run starts from an empty trial store, so every trial is simulated; the
local pool's start-up is inside the time, the Dask LocalCluster (127.0.0.1,
2 worker processes of 1 thread) is started once beforehand, as a running
cluster would be. Runs are interleaved so that drift hits every variant.
Medians and fastest runs are printed with the load average: another
process busy on the machine inflates every figure and hides the speed-up. Targets on a 2-core
machine: speed-up 2 vs 1 worker >= 1.8x, Dask overhead against the 2-worker
local pool <= 10 %, paper campaign <= 60 s, and at most 1.5x its wall time before
the step-size policy and the landing phase (uniform 1e-4 s steps, runs ending
0.05 s after apogee; commit 9ede123): 18 s on 2 workers.
"""

import argparse
import logging
import os
import statistics
import tempfile
import time
from pathlib import Path

from surrogate.doe import load_design, run_campaign

BEFORE_2_WORKERS_S = 18.0


def timed(design, out: Path, **kwargs) -> float:
    t0 = time.perf_counter()
    res = run_campaign(design, out, progress=False, **kwargs)
    wall = time.perf_counter() - t0
    assert res.n_reused == 0, "every trial must be simulated"
    return wall


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--design", default="paper", help="named design or design file")
    args = ap.parse_args()
    logging.basicConfig(level=logging.WARNING)
    from distributed import LocalCluster

    for name in list(logging.root.manager.loggerDict):
        if name.startswith("distributed"):
            logging.getLogger(name).setLevel(logging.WARNING)

    design = load_design(args.design)
    load_before = os.getloadavg()[0]
    times = {"local-1": [], "local-2": [], "dask-2": []}
    with tempfile.TemporaryDirectory() as tmp, LocalCluster(
        n_workers=2, processes=True, host="127.0.0.1", threads_per_worker=1,
        dashboard_address="127.0.0.1:0",
    ) as cluster:
        variants = {
            "local-1": {"jobs": 1},
            "local-2": {"jobs": 2},
            "dask-2": {"scheduler": cluster.scheduler_address},
        }
        for r in range(args.repeats):
            for name, kwargs in variants.items():
                out = Path(tmp) / f"{name}-{r}.csv"
                times[name].append(timed(design, out, **kwargs))
                print(f"  run {r + 1} {name}: {times[name][-1]:.2f} s", flush=True)
            # every variant produced the same dataset
            texts = {(Path(tmp) / f"{n}-{r}.csv").read_text() for n in variants}
            assert len(texts) == 1, "the variants disagree"
    print(f"{design.name}: {len(design)} trials, {args.repeats} runs each; load average "
          f"{load_before:.2f} before, {os.getloadavg()[0]:.2f} after ({os.cpu_count()} cores; "
          f"other work on the machine inflates every figure, the fastest run least)")
    med = {k: statistics.median(v) for k, v in times.items()}
    best = {k: min(v) for k, v in times.items()}
    rows = [
        ("local pool, 1 worker", "{:.2f} s", lambda t: t["local-1"], ""),
        ("local pool, 2 workers", "{:.2f} s", lambda t: t["local-2"], "target <= 60 s"),
        ("speed-up 2 vs 1 worker", "{:.2f}x", lambda t: t["local-1"] / t["local-2"],
         "target >= 1.8x"),
        ("Dask LocalCluster, 2 workers", "{:.2f} s", lambda t: t["dask-2"], ""),
        ("Dask overhead vs local pool", "{:+.1%}", lambda t: t["dask-2"] / t["local-2"] - 1,
         "target <= 10 %"),
        (f"2 workers vs before ({BEFORE_2_WORKERS_S:g} s)", "{:.2f}x",
         lambda t: t["local-2"] / BEFORE_2_WORKERS_S, "target <= 1.5x"),
    ]
    print(f"{'':30s} {'median':>9s} {'fastest':>9s}")
    for label, fmt, value, target in rows:
        print(f"{label:30s} {fmt.format(value(med)):>9s} {fmt.format(value(best)):>9s}  {target}")

if __name__ == "__main__":
    main()
