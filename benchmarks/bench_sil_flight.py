"""The per-call cost of the flight law: the exported C through ctypes against the Python twin.

Builds the default table's float C with a flight law (the SIL build, in a
temporary cache), then times ``step`` on a recorded sequence of 2000 readings
(ground, take-off, both phases of a flight, touchdown) for each.

Run: python benchmarks/bench_sil_flight.py   (prints µs per call, median of 15 repeats)
"""

from __future__ import annotations

import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from surrogate.control.flight import FlightLawParams
from surrogate.control.flight_meta import flight_law_of, flight_meta
from surrogate.optimise import OptimiseConfig, demo_fits, optimise_table
from surrogate.verify.sil import load_flight_law

REPEATS = 15


def _readings(n: int = 2000) -> list[tuple[float, ...]]:
    rng = np.random.default_rng(0)
    k = np.arange(n)
    az = np.where((k // 500) % 2 == 1, 0.2, 9.81) + rng.normal(0.0, 0.3, n)
    az[(k % 1000 < 3) & (k > 0)] = 30.0  # touchdown
    x = np.column_stack([rng.normal(0.0, 0.3, n), rng.normal(0.0, 3.0, n),
                         rng.normal(0.0, 0.3, n), az, 150.0 + rng.normal(0.0, 2.0, n),
                         150.0 + rng.normal(0.0, 2.0, n)])
    return [tuple(r) for r in x.tolist()]


def _per_call_us(law, readings) -> float:
    times = []
    for _ in range(REPEATS):
        law.reset()
        step = law.step
        t0 = time.perf_counter()
        for r in readings:
            step(*r)
        times.append((time.perf_counter() - t0) / len(readings) * 1e6)
    return statistics.median(times)


def main() -> int:
    table = optimise_table(demo_fits(), OptimiseConfig())
    table.meta["flight"] = flight_meta(FlightLawParams(), 6.0, 242.0, 1.2)
    readings = _readings()
    with tempfile.TemporaryDirectory() as d:
        cache = Path(d) / "sil"
        cache.mkdir(mode=0o700)
        c_law = load_flight_law(table, cache_dir=cache)
        py_law = flight_law_of(table)
        flights = sum(py_law.step(*r)[0] for r in readings)
        print(f"flight law step, {len(readings)} readings ({flights} in the air), median of "
              f"{REPEATS} repeats")
        c_us = _per_call_us(c_law, readings)
        py_us = _per_call_us(py_law, readings)
        print(f"  C through ctypes: {c_us:6.2f} us per call")
        print(f"  Python twin:      {py_us:6.2f} us per call ({py_us / c_us:.1f} x)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
