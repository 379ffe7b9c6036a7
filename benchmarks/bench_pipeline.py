"""Wall time of `surrogate run` from scratch, per stage; of a no-change rerun; of --help.

Run: python benchmarks/bench_pipeline.py [--study studies/paper.toml] [--reruns 5]
                                         [--workdir DIR]
The study runs in a fresh temporary directory (nothing cached), or in DIR, where
a run finished before is reused (only the reruns and --help are then timed).
Targets: no-change rerun of the paper study under 1 s, `surrogate --help` under 0.3 s.
"""

import argparse
import contextlib
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def _timed(cmd, cwd, n):
    times = []
    for _ in range(n):
        t0 = time.perf_counter()
        out = subprocess.run(cmd, cwd=cwd, check=True, capture_output=True, text=True)
        times.append(time.perf_counter() - t0)
    return times, out.stdout


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--study", default=str(Path(__file__).parents[1] / "studies" / "paper.toml"))
    ap.add_argument("--reruns", type=int, default=5)
    ap.add_argument("--workdir", default=None, help="working directory to run in and keep")
    args = ap.parse_args()
    study = Path(args.study).resolve()
    with contextlib.ExitStack() as stack:
        workdir = (Path(args.workdir) if args.workdir
                   else Path(stack.enter_context(tempfile.TemporaryDirectory())))
        workdir.mkdir(parents=True, exist_ok=True)
        cmd = [sys.executable, "-m", "surrogate", "run", str(study), "--quiet"]
        t0 = time.perf_counter()
        out = subprocess.run(cmd, cwd=workdir, check=True, capture_output=True, text=True)
        total = time.perf_counter() - t0
        run_dir = Path(out.stdout.split("run directory: ")[1].split()[0])
        manifest = json.loads((workdir / run_dir / "manifest.json").read_text())
        if "nothing to do" in out.stdout:
            print(f"study {study.name}: reusing the finished run in {workdir / run_dir}")
        else:
            print(f"study {study.name}, from scratch: {total:.1f} s wall (target <= 180 s)")
            for name, st in manifest["stages"].items():
                print(f"  {name:9s} {st['seconds']:7.2f} s")
        reruns, stdout = _timed(cmd, workdir, args.reruns)
        assert "nothing to do" in stdout, stdout
        print(f"no-change rerun: median {statistics.median(reruns):.3f} s of {args.reruns} "
              f"(fastest {min(reruns):.3f} s; target < 1 s)")
        helps, stdout = _timed([sys.executable, "-m", "surrogate", "--help"], workdir,
                               args.reruns)
        assert "usage: surrogate" in stdout
        print(f"surrogate --help: median {statistics.median(helps):.3f} s of {args.reruns} "
              f"(fastest {min(helps):.3f} s; target < 0.3 s)")


if __name__ == "__main__":
    main()
