"""Wall time and trial count of a sensitivity study on local workers, from an empty store.

Run: python benchmarks/bench_sensitivity.py [--study studies/sensitivity.toml] [--jobs 2]
     [--trajectories R --base-samples N]   (a smaller run, projected to the full study)

Prints the vehicles and trials run, the wall time, the median trial time
(from the trial store), the time per vehicle and the load average: another
process busy on the machine inflates every figure. With --trajectories or
--base-samples the run is smaller than the study and the full study's wall
time is projected from the time per vehicle. Target: the default study under
15 minutes on 2 workers. Cost: (1 + r (k + 1) + N (m + 2)) vehicles x the
reduced design's trials, for k screened and m Sobol' parameters.
"""

import argparse
import dataclasses
import logging
import os
import sqlite3
import statistics
import tempfile
import time

from surrogate.sensitivity import load_sensitivity_study, run_sensitivity


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--study", default="studies/sensitivity.toml")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--trajectories", type=int, default=None)
    ap.add_argument("--base-samples", type=int, default=None)
    args = ap.parse_args()
    logging.basicConfig(level=logging.WARNING)
    full = load_sensitivity_study(args.study)
    study = full
    if args.trajectories:
        study = dataclasses.replace(study, morris=dataclasses.replace(
            study.morris, trajectories=args.trajectories))
    if args.base_samples:
        study = dataclasses.replace(study, sobol=dataclasses.replace(
            study.sobol, base_samples=args.base_samples))
    with tempfile.TemporaryDirectory() as tmp:
        study = dataclasses.replace(study, study=dataclasses.replace(study.study, run_dir=tmp))
        load0 = os.getloadavg()[0]
        t0 = time.perf_counter()
        res = run_sensitivity(study, jobs=args.jobs, progress=False, figures=False)
        wall = time.perf_counter() - t0
        load1 = os.getloadavg()[0]
        with sqlite3.connect(os.path.join(tmp, "trials.sqlite")) as db:
            elapsed = [r[0] for r in db.execute("SELECT elapsed_s FROM trials")]
    s = res.summary
    per_vehicle = wall / s["vehicles"]
    full_vehicles = 1 + full.n_morris() + full.n_sobol()
    print(f"study {args.study}: {len(study.names)} parameters, {s['design_trials']} trials "
          f"per vehicle, {args.jobs} workers")
    print(f"run:  {s['vehicles']} vehicles, {s['trials']} trials ({s['simulated']} simulated)"
          f" in {wall:.1f} s = {wall / 60:.1f} min")
    print(f"      median trial {statistics.median(elapsed):.3f} s, {per_vehicle:.2f} s per "
          f"vehicle, load average {load0:.1f} -> {load1:.1f}")
    if s["vehicles"] != full_vehicles:
        print(f"full: {full_vehicles} vehicles, projected {per_vehicle * full_vehicles / 60:.1f}"
              " min")


if __name__ == "__main__":
    main()
