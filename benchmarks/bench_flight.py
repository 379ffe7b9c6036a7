"""Figures of the ballistic phase on the Table-1 design (docs/physics.rst, "The flight").

Run: python benchmarks/bench_flight.py [--min-speed 9] [--takeoff]

- The conditioning of ``pitch_rate_t2_rad_s``: the chassis' nose-up pitch rate
  sampled 1 ms before and after t2 (interpolated between recorded samples), minus
  its value at t2; median and largest magnitude over the trials at or above
  ``--min-speed``; beside it ``pitch_rate_flight_rad_s`` and the flight's mean rate.
- With ``--takeoff``: the delay from the true take-off (the first sample of the
  flight the metrics use) to the flight law's detection on the ideal 1 kHz IMU (the
  law's defaults), and how many detections fire between t1 and the take-off.
"""

import argparse
import math
import statistics
import time

import numpy as np

from surrogate.doe import paper_design
from surrogate.sim import SimConfig, simulate


def rate_at(traj, t_s: float) -> float:
    """Nose-up pitch rate at ``t_s`` (linear between samples)."""
    return float(-np.interp(t_s, traj["t"], traj["theta_dot"]))


def conditioning(points) -> None:
    d_minus, d_plus, gap = [], [], []
    for p in points:
        res = simulate(p.ho_m, p.vc_m_s, p.cav_ns_mm)
        row, traj = res.row, res.trajectory
        if not math.isfinite(row["t2_s"]):
            continue
        t2, r2 = row["t2_s"], row["pitch_rate_t2_rad_s"]
        d_minus.append(rate_at(traj, t2 - 1e-3) - r2)
        d_plus.append(rate_at(traj, t2 + 1e-3) - r2)
        if math.isfinite(row["pitch_rate_flight_rad_s"]):
            gap.append(abs(r2 - row["pitch_rate_flight_rad_s"]))
    for name, d in (("t2 - 1 ms", d_minus), ("t2 + 1 ms", d_plus)):
        a = np.abs(d)
        print(f"pitch_rate_t2_rad_s at {name}: n={a.size} median |change| "
              f"{np.median(a):.2f} rad/s, max {a.max():.2f} rad/s")
    both = np.maximum(np.abs(d_minus), np.abs(d_plus))
    print(f"either side: median {np.median(both):.2f} rad/s, max {both.max():.2f} rad/s")
    if gap:
        print(f"|pitch_rate_t2 - pitch_rate_flight| over {len(gap)} flights: median "
              f"{statistics.median(gap):.2f} rad/s, max {max(gap):.2f} rad/s")


def takeoff(points) -> None:
    cfg = SimConfig.from_dict({"flight": {"enabled": True}})
    delays, early, missed = [], 0, 0
    for p in points:
        res = simulate(p.ho_m, p.vc_m_s, p.cav_ns_mm, config=cfg)
        row, traj = res.row, res.trajectory
        if not math.isfinite(row["landing_s"]) or row["airborne_s"] <= 0.0:
            continue
        t, on = traj["t"], traj["flight_active"] > 0.5
        ta = row["landing_s"] - row["airborne_s"]
        rise = np.flatnonzero(on & ~np.r_[False, on[:-1]])
        early += bool(np.any((t[rise] >= row["t1_s"]) & (t[rise] < ta)))
        after = rise[t[rise] >= ta]
        if after.size and t[after[0]] < row["landing_s"]:
            delays.append(1e3 * (t[after[0]] - ta))
        else:
            missed += 1
    d = np.asarray(delays)
    print(f"take-off detection over {d.size + missed} flights: delay median {np.median(d):.1f} "
          f"ms, p90 {np.percentile(d, 90):.1f} ms, max {d.max():.1f} ms; not detected before "
          f"the landing: {missed}; a detection between t1 and the take-off: {early}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--min-speed", type=float, default=9.0)
    ap.add_argument("--takeoff", action="store_true")
    args = ap.parse_args()
    points = [p for p in paper_design().points if p.vc_m_s >= args.min_speed]
    t0 = time.perf_counter()
    conditioning(points)
    if args.takeoff:
        takeoff(points)
    print(f"{len(points)} trials, {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
