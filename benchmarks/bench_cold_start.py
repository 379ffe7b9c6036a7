"""The first run on a fresh machine against a warm run: the cost of compiling the
simulator's numba functions (no on-disk cache) and of building the exported C.

Each case runs in a fresh copy of the package (``git archive`` of HEAD into a
temporary directory, so its compiled cache is empty and its source hash is the
repository's), in its own process, twice: the first run compiles, the second
finds the cache. Cases: one paper trial (hO = 50 % wr, 9 m/s, c_AV = 1.6 Ns/mm),
and the quick study of the outputs check (``tests/pipeline/golden/study.toml``:
DoE, fit, optimise, every export, four SIL verification points) on 2 workers.

Run: python benchmarks/bench_cold_start.py [--repeats N]
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TRIAL = ("from surrogate.sim import simulate; "
         "assert simulate(0.5 * 0.0745, 9.0, 1.6).row['status'] == 'ok'")


def _fresh_copy(into: Path) -> Path:
    """HEAD's tree (package, studies, designs, tests' study) in ``into``."""
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", "HEAD"], check=True,
                             capture_output=True).stdout
    subprocess.run(["tar", "-x", "-C", str(into)], input=archive, check=True)
    return into


def _timed(cmd: list[str], cwd: Path, env: dict) -> float:
    t0 = time.perf_counter()
    subprocess.run(cmd, cwd=cwd, env=env, check=True, stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL)
    return time.perf_counter() - t0


def _case(name: str, make_cmd, repeats: int) -> None:
    cold, warm = [], []
    for _ in range(repeats):
        with tempfile.TemporaryDirectory() as tmp:
            root = _fresh_copy(Path(tmp))
            env = {**os.environ, "PYTHONPATH": str(root), "XDG_CACHE_HOME": str(root / ".xdg")}
            cmd = make_cmd(root)
            cold.append(_timed(cmd, root, env))
            shutil.rmtree(root / "runs", ignore_errors=True)  # the study again from scratch
            warm.append(_timed(cmd, root, env))
    c, w = statistics.median(cold), statistics.median(warm)
    print(f"{name}: first run {c:.1f} s, warm run {w:.1f} s, difference {c - w:.1f} s "
          f"(medians of {repeats})")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeats", type=int, default=1)
    args = ap.parse_args()
    py = sys.executable
    _case("one trial", lambda root: [py, "-c", TRIAL], args.repeats)

    def study(root: Path) -> list[str]:
        shutil.copy(root / "tests/pipeline/golden/study.toml", root / "studies/golden.toml")
        return [py, "-m", "surrogate", "run", "studies/golden.toml", "--jobs", "2", "--quiet"]

    _case("quick study (golden), 2 workers", study, args.repeats)


if __name__ == "__main__":
    main()
