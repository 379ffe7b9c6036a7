"""Exports the default table to C, compiles benchmarks/bench_lookup.c with gcc -O2, runs it.

Run: python benchmarks/bench_lookup.py   (prints ns per call, median of 31 runs)
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
from pathlib import Path

from surrogate.export import export_table
from surrogate.optimise import OptimiseConfig, demo_fits, optimise_table

HERE = Path(__file__).resolve().parent


def main() -> int:
    table = optimise_table(demo_fits(), OptimiseConfig())
    with tempfile.TemporaryDirectory() as d:
        export_table(table, d, ["c"])
        exe = Path(d) / "bench_lookup"
        cmd = ["gcc", "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-pedantic", "-I", d,
               str(HERE / "bench_lookup.c"), str(Path(d) / "crossing_table.c"), "-lm", "-o",
               str(exe)]
        subprocess.run(cmd, check=True)
        print(" ".join(["gcc", "-std=c99", "-O2", "..."]), f"({table.vc_m_s.size} x "
              f"{table.ho_m.size} table)")
        r = subprocess.run([str(exe)], capture_output=True, text=True, check=True)
        sys.stdout.write(r.stdout)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
