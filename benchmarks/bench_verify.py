"""Wall time of `surrogate verify` with software in the loop, on a fresh trial store.

Run: python benchmarks/bench_verify.py TABLE.csv [--fits FITS.json] [--points 200]
                                      [--jobs 2] [--seed 0] [--sim-config TOML]
Runs `surrogate verify TABLE.csv --sil --points N --jobs J` once in a temporary
directory (nothing reused from a store) and prints its wall time, the time per
simulated trial (2 N trials: closed loop and baseline) and the report's gate line.
Example: python benchmarks/bench_verify.py runs/paper/optimise/table.csv \\
             --fits runs/paper/fit/fits.json
"""

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("table")
    ap.add_argument("--fits")
    ap.add_argument("--sim-config")
    ap.add_argument("--points", type=int, default=200)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "verify.csv"
        cmd = [sys.executable, "-m", "surrogate", "verify", str(Path(args.table).resolve()),
               "--sil", "--points", str(args.points), "--jobs", str(args.jobs), "--seed",
               str(args.seed), "--out", str(out), "--fail-under", "0", "-q"]
        if args.fits:
            cmd += ["--fits", str(Path(args.fits).resolve())]
        if args.sim_config:
            cmd += ["--sim-config", str(Path(args.sim_config).resolve())]
        t0 = time.perf_counter()
        proc = subprocess.run(cmd, capture_output=True, text=True)
        wall = time.perf_counter() - t0
    if proc.returncode != 0:
        sys.exit(f"surrogate verify failed ({proc.returncode}): {proc.stderr.strip()}")
    lines = proc.stdout.strip().splitlines()
    print(f"surrogate verify --sil, {args.points} points, {args.jobs} workers: "
          f"{wall:.1f} s wall, {wall / (2 * args.points):.3f} s per trial")
    print(lines[0])
    print(lines[-1])


if __name__ == "__main__":
    main()
