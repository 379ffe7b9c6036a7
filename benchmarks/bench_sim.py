"""Wall time of one paper trial, the per-step cost against bare stepSimulation and,
with ``--convergence``, the trajectory error of every Table-1 trial against the same
model at ten times finer steps.

Run: python benchmarks/bench_sim.py [--repeats N] [--convergence] [--jobs J]
Trial: hO = 50 % wr, vc = 9 m/s, c_AV = 1.6 Ns/mm (hold speed), one core.
Before the step-size policy (uniform 1e-4 s steps, run ending 0.05 s after
apogee; commit 9ede123): 0.10 s per trial, 34 us per step, ratio 4.0.
The motor line and the drivetrain's inertia (commit ff61883 before them, back to
back, CPU time, medians of six alternating rounds of nine trials): 0.181 s against
0.188 s per trial, 29.4 against 30.2 us per step (+2.8 %; the run has 6213 steps
instead of 6181).
With the slip computed in one compiled loop (three alternating rounds of nine,
wall time, medians): 0.179 s against 0.189 s per trial, 28.9 against 30.4 us per
step; the step loop alone (``run_trial`` on a reused client, CPU time): 28.0
against 28.5 us per step (+1.6 %), the metrics 1.3 against 2.4 ms.
One compiled call per step on arrays (state checks, wheel centres, damper lag, step
size, forces, events, record) and the flight law called only at its instants (commit
462c21a before, two alternating rounds of five, shared machine, medians): 0.166 s
against 0.197 s per trial, 26.8 against 31.7 us per step (ratio 3.0 against 3.5); the
step loop alone 24.4 against 30.3 us (ratio 2.7 against 3.3). The profiler puts 59 %
of the loop in pybullet's calls (stepSimulation 40 %, about 1.1 bare steps; reading
and setting the joints 17 %), 41 % in ours.
The compiled step loop on Bullet's C API (``surrogate.sim.fastloop``) against the Python
loop, both in one run (``--repeats 3``, medians, shared machine): see docs/physics.rst.
``--campaign`` times 25 trials (hO 25..100 % wr x vc 3..15 m/s, c_AV 1.6) one after
the other on each path.
"""

import argparse
import cProfile
import pstats
import statistics
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pybullet as p

from surrogate.sim import SimConfig, fastloop, simulate, validate_trial
from surrogate.sim.contact import ContactLaw
from surrogate.sim.convergence import crossing_error, refined_config
from surrogate.sim.model import VehicleGeometry, build_vehicle

WR = 0.0745
BEFORE = {"trial_s": 0.10, "step_us": 34.0, "ratio": 4.0}


def bare_step_us(cfg: SimConfig, steps: int) -> float:
    geom = VehicleGeometry.from_config(cfg, ContactLaw.from_config(cfg.contact))
    client = p.connect(p.DIRECT)
    try:
        p.setPhysicsEngineParameter(fixedTimeStep=cfg.solver.time_step_s, numSubSteps=0,
                                    physicsClientId=client)
        p.setGravity(0, 0, -9.81, physicsClientId=client)
        build_vehicle(client, cfg, geom, visuals=False)
        t0 = time.perf_counter()
        for _ in range(steps):
            p.stepSimulation(physicsClientId=client)
        return (time.perf_counter() - t0) / steps * 1e6
    finally:
        p.disconnect(client)


def loop_step_us(cfg: SimConfig, repeats: int) -> tuple[float, int]:
    """Median per-step wall time of the step loop alone (``run_trial``, no metrics)."""
    from surrogate.sim.stepper import run_trial

    trial = validate_trial(0.5 * WR, 9.0, 1.6, None, cfg)
    out = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        traj = run_trial(trial, cfg)
        out.append((time.perf_counter() - t0) / len(traj.data) * 1e6)
    return statistics.median(out), len(traj.data)


def profile_split(cfg: SimConfig) -> dict[str, float]:
    """Share of the step loop's time (cProfile, own time) in each pybullet call and in ours."""
    from surrogate.sim.stepper import run_trial

    trial = validate_trial(0.5 * WR, 9.0, 1.6, None, cfg)
    run_trial(trial, cfg)
    prof = cProfile.Profile()
    prof.enable()
    for _ in range(3):
        run_trial(trial, cfg)
    prof.disable()
    stats = pstats.Stats(prof).stats
    split, total = {}, 0.0
    for (_, _, name), (_, _, own, _, _) in stats.items():
        key = (name[len("<built-in method pybullet."):-1] if "pybullet." in name
               else "compiled loop" if name == "run_steps" else "ours")
        if key in ("connect", "disconnect", "resetSimulation", "createMultiBody",
                   "resetJointState", "createCollisionShape", "createVisualShape",
                   "changeDynamics", "setGravity"):
            continue  # the scene's set-up, not the steps
        split[key] = split.get(key, 0.0) + own
        total += own
    return {k: v / total for k, v in sorted(split.items(), key=lambda kv: -kv[1]) if v / total
            > 0.005}


def _pair(case):
    h, v, c = case
    cfg = SimConfig()
    a = simulate(h * WR, v, c, config=cfg)
    b = simulate(h * WR, v, c, config=refined_config(cfg))
    return case, max(crossing_error(a, b).values())


def convergence(jobs: int) -> None:
    cases = [(h, v, c) for h in (0.25, 0.5, 0.8, 0.9, 1.0) for v in (3.0, 6.0, 9.0, 12.0, 15.0)
             for c in (0.4, 0.8, 1.6, 3.2, 6.4)]
    with ProcessPoolExecutor(jobs) as pool:
        out = list(pool.map(_pair, cases))
    worst = np.array([e for _, e in out])
    k = int(np.argmax(worst))
    print(f"Table 1, {len(cases)} trials, default vs 10x finer steps, worst signal per trial "
          f"(RMS over the crossing, relative to range): median {100 * np.median(worst):.2f} %, "
          f"max {100 * worst.max():.2f} % at {out[k][0]}, over 1 %: {int((worst > 0.01).sum())}")


def trial_step_us(cfg: SimConfig, repeats: int):
    """Median wall time of one ``simulate`` (s) and per step (us), and the last result."""
    walls, per_step = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        res = simulate(0.5 * WR, 9.0, 1.6, config=cfg)
        wall = time.perf_counter() - t0
        walls.append(wall)
        per_step.append(wall / res.row["n_steps"] * 1e6)
    return statistics.median(walls), statistics.median(per_step), res


def in_compiled_call_us(cfg: SimConfig, repeats: int) -> float:
    """Median per-step time spent inside the compiled loop's calls (``run_steps``)."""
    from surrogate.sim.stepper import run_trial

    trial = validate_trial(0.5 * WR, 9.0, 1.6, None, cfg)
    inner, spent, out = fastloop.run_steps, [0.0], []

    def timed(*args):
        t0 = time.perf_counter()
        try:
            return inner(*args)
        finally:
            spent[0] += time.perf_counter() - t0

    fastloop.run_steps = timed
    try:
        for _ in range(repeats):
            spent[0] = 0.0
            n = len(run_trial(trial, cfg).data)
            out.append(spent[0] / n * 1e6)
    finally:
        fastloop.run_steps = inner
    return statistics.median(out)


def campaign_s(cfg: SimConfig) -> float:
    """Wall time of 25 trials, one after the other."""
    t0 = time.perf_counter()
    for h in (0.25, 0.5, 0.8, 0.9, 1.0):
        for v in (3.0, 6.0, 9.0, 12.0, 15.0):
            simulate(h * WR, v, 1.6, config=cfg)
    return time.perf_counter() - t0


def compare_paths(cfg: SimConfig, repeats: int, campaign: bool) -> None:
    """Both step loops and a bare step, side by side: per-step cost and its ratio to a
    bare step. Each of ``repeats`` rounds measures every figure once, one after the
    other (a bare run of the trial's step count first), so that a slower spell of the
    machine weighs on a round's figures alike; the medians are over the rounds, the
    ratios those of each round."""
    for on in (True, False):
        fastloop.COMPILED = on
        simulate(0.5 * WR, 9.0, 1.6, config=cfg)  # compile, warm up
    fastloop.COMPILED = True
    n = simulate(0.5 * WR, 9.0, 1.6, config=cfg).row["n_steps"]
    rounds = []
    for _ in range(repeats):
        row = {"bare": bare_step_us(cfg, n)}
        for name, on in (("compiled", True), ("python", False)):
            fastloop.COMPILED = on
            wall, step_us, _ = trial_step_us(cfg, 1)
            row[name] = (wall, step_us, loop_step_us(cfg, 1)[0])
        fastloop.COMPILED = True
        row["inside"] = in_compiled_call_us(cfg, 1)
        rounds.append(row)
    med = statistics.median
    bare = med(r["bare"] for r in rounds)
    print(f"bare stepSimulation on the same multibody ({n} steps): {bare:.1f} us per step "
          f"(median of {repeats} rounds, {min(r['bare'] for r in rounds):.1f}-"
          f"{max(r['bare'] for r in rounds):.1f})")
    print(f"{'path':10s} {'trial s':>8s} {'us/step':>8s} {'ratio':>6s} {'loop us':>8s} "
          f"{'ratio':>6s} {'25 trials s':>12s}")
    for name, on in (("compiled", True), ("python", False)):
        fastloop.COMPILED = on
        camp = campaign_s(cfg) if campaign else None
        wall, step_us, loop_us = (med(r[name][i] for r in rounds) for i in range(3))
        trial_ratio = med(r[name][1] / r["bare"] for r in rounds)
        loop_ratio = med(r[name][2] / r["bare"] for r in rounds)
        print(f"{name:10s} {wall:8.3f} {step_us:8.1f} {trial_ratio:6.2f} {loop_us:8.1f} "
              f"{loop_ratio:6.2f} {'' if camp is None else f'{camp:12.2f}'}")
    fastloop.COMPILED = True
    inside = med(r["inside"] for r in rounds)
    ratio = med(r["inside"] / r["bare"] for r in rounds)
    print(f"inside the compiled loop's calls: {inside:.1f} us per step, ratio {ratio:.2f} "
          "(the rest of the loop's time is the trial's set-up: build, reset)")


def print_split(cfg: SimConfig) -> None:
    """The profiler's split of each path's step loop."""
    for name, on in (("compiled", True), ("python", False)):
        fastloop.COMPILED = on
        split = profile_split(cfg)
        ours = split.get("ours", 0.0)
        inner = split.get("compiled loop", 0.0)
        print(f"split of the {name} step loop's time (cProfile, own time): pybullet's Python "
              f"calls {100 * (1 - ours - inner):.0f} % ("
              + ", ".join(f"{k} {100 * v:.0f} %" for k, v in split.items()
                          if k not in ("ours", "compiled loop"))
              + f"), the compiled loop {100 * inner:.0f} %, the rest of ours "
              f"{100 * ours:.0f} %")
    fastloop.COMPILED = True


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeats", type=int, default=9)
    ap.add_argument("--convergence", action="store_true")
    ap.add_argument("--campaign", action="store_true")
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args()
    cfg = SimConfig()
    res = simulate(0.5 * WR, 9.0, 1.6, config=cfg)
    dts = res.trajectory["dt"]
    kinds = ", ".join(f"{int(np.sum(np.isclose(dts, d)))} of {d:g} s" for d in np.unique(dts))
    print(f"trial hO=50%wr vc=9 m/s c_AV=1.6 Ns/mm: {res.row['n_steps']} steps ({kinds}), "
          f"{res.trajectory['t'][-1]:.3f} s simulated (to the landing); medians of "
          f"{args.repeats}; loop: run_trial alone, no metrics (before: "
          f"{BEFORE['trial_s']:.2f} s, {BEFORE['step_us']:.0f} us, ratio {BEFORE['ratio']:.1f})")
    compare_paths(cfg, args.repeats, args.campaign)
    print_split(cfg)
    if args.convergence:
        convergence(args.jobs)


if __name__ == "__main__":
    main()
