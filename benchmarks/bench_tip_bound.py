"""Is a tip-over rate of half the baseline's reachable by the climb setting alone?

Run: python benchmarks/bench_tip_bound.py [RUN_DIR] [--jobs 2] [--cav-levels 5]
[--tau-levels 5] [--points N] [--uniform CAV:TAU ...] [--no-grid]

RUN_DIR (default ``runs/paper`` of the repository) is a pipeline run with a flight law: its
``verify/verify.csv`` and ``verify.summary.json``, ``optimise/table.csv`` (whose
meta carries the law), ``flight/simulator.toml`` (the vehicle the closed-loop check
simulates) and ``fit/fits.json`` (the design box). Nothing is written.

1. **Grid.** Every verification point where the table tips over is simulated again
   at every climb setting of a grid, through the verification's closed loop
   (:class:`~surrogate.control.TableController`: maximum damping until the obstacle is
   detected 1 m ahead, then the setting, damper lag 10 ms; the table's flight law from
   take-off to touchdown): c_AV at ``--cav-levels`` values over the table's damper
   range, ends included, and the torque policy hold-speed or a constant τ at
   ``--tau-levels`` values over the design box's τ range (fits.json). The setting
   (c_AV max, hold-speed) is the verification's law arm; every other setting is
   decided the same way, from a fixed lookup. A point is saved when at least one
   setting does not tip over; the "best climb on the grid" tips over at the points no
   setting saves (the table's other points are kept as they are: the table did not tip
   there, and the grid is only searched where it did).

2. **Rates.** The table's, the baseline's and the best grid climb's tip-over rates on
   all points, Wilson 95 % intervals, the ratio to the baseline; the same by band of
   hO (% of the wheel radius) and of vc; the points saved only by hold-speed or only
   by a constant torque; the settings that save most. The best grid climb is an
   oracle (the best of the grid's settings chosen per point, after the fact); a
   ``--uniform`` setting is simulated at every point, a climb any table can command
   (a trial that does not finish ``ok`` counts as tipping there).

3. **Drive bound** for the points no setting saves, from the grid trial most favourable
   to a flight law (the one whose needed correction, below, lies least beyond the
   capacity; so a point is out of reach only if it is at every setting). Take-off is
   the first sample of the flight the metrics use (``landing_s - airborne_s``).
   Airborne, the angular momentum about the CoM,
   ``L`` (:func:`~surrogate.sim.flightmetrics.angular_momentum`), is fixed; with
   ``I`` the vehicle's pitch inertia about its CoM at take-off
   (:func:`~surrogate.sim.flightmetrics.pitch_inertia`), ``a = 4 I_w + s G I_r`` the
   spin angular momentum per rad/s of the mean wheel speed ω̄ (relative to the
   chassis; wheels plus the geared rotor, s the gear direction) and
   ``b = 4 I_w + G² I_r`` the spin inertia the wheel torques accelerate
   (:mod:`surrogate.sim.drivetrain`), the nose-up pitch rate at wheel speed ω̄ is
   ``q(ω̄) = q_0 + (a / I)(ω̄ − ω̄_0)``, and four wheel torques τ per wheel move ω̄ at
   ``dω̄/dt = 4 τ / b'``, ``b' = b − a² / I`` (from ``L`` fixed and the spin equation).
   ``q_0 = −(L − a ω̄_0) / I`` is the rate the vehicle keeps with its wheels held at
   the take-off speed ω̄_0 (θ_0 the take-off pitch, nose-up; ``T`` the flight time, held
   as in that trial). The suspension's rebound right after take-off also moves
   momentum, so the landing with the wheels held is taken from the trial itself:
   ``θ_free = θ_land − (a / I) ∫_0^T (ω̄(t) − ω̄_0) dt`` (the second term is what its
   flight law did; ``θ_free ≈ θ_0 + q_0 T``). To land level:

   - **rate** (an instant change at take-off): needed ``Δq = −θ_free / T``, i.e.
     ``I Δq`` of chassis angular momentum; capacity ``(a / I) Δω̄`` with ``Δω̄`` up to
     ``ω_0 − ω̄_0`` nose-up (the no-load speed ω_0) and down to ``−ω_0`` nose-down
     (full reverse on the motor line; down to 0, a stop, is printed beside it), each
     also at most ``4 τ_lim T / b'`` (torque × time, τ_lim the current limit,
     τ_brake when braking);
   - **angle** (the torque-limited bound): the largest nose-up and nose-down
     corrections any law can make, ``(a / I) ∫_0^T (ω̄(t) − ω̄_0) dt`` with ω̄ driven
     at the motor line's highest (lowest) torque at its speed from ω̄_0
     (:class:`~surrogate.control.motor.MotorLine`; bang-bang maximises the integral
     since ω̄ is monotone in the torque history); needed ``−θ_free``.

   A point is out of reach when the needed correction exceeds the capacity (no flight
   law of this drive lands it level); within it, a better law might. Points that tip
   over before take-off, or never fly, are out of any flight law's reach.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

HO_BANDS_PCT = ((0.0, 25.0), (25.0, 50.0), (50.0, 80.0), (80.0, 100.0))
VC_BANDS_M_S = ((3.0, 6.0), (6.0, 9.0), (9.0, 12.0), (12.0, 15.0))
_CACHE: dict = {}


class FixedLookup:
    """A lookup that decides one climb setting everywhere (τ None: hold speed)."""

    def __init__(self, cav_ns_mm: float, tau_nm: float | None):
        from surrogate.control import Decision

        self.decision = Decision(float(cav_ns_mm), tau_nm)

    def decide(self, vc_m_s: float, ho_m: float):
        return self.decision


def spin_coefficients(vehicle, drive) -> tuple[float, float]:
    """(a, b): spin momentum per rad/s of ω̄, 4 I_w + s G I_r, and spin inertia the
    wheel torques accelerate, 4 I_w + G² I_r (kg m²).

    >>> from types import SimpleNamespace as N
    >>> a, b = spin_coefficients(N(wheel_inertia_kg_m2=5.5e-4),
    ...                          N(gear_ratio=14.0, rotor_inertia_kg_m2=3.3e-6, gear_direction=-1))
    >>> round(a, 7), round(b, 7)
    (0.0021538, 0.0028468)
    """
    iw, g, ir = vehicle.wheel_inertia_kg_m2, drive.gear_ratio, drive.rotor_inertia_kg_m2
    return 4.0 * iw + drive.gear_direction * g * ir, 4.0 * iw + g * g * ir


def rate_capacity(w0_rad_s, a, inertia, b_eff, airborne_s, motor) -> dict:
    """Largest nose-up and nose-down pitch-rate changes (rad/s) from wheel speed ``w0_rad_s``:
    ``(a / I) Δω̄``, Δω̄ to the no-load speed (up), to its reverse or to 0 (down), each at
    most torque × time ``4 τ T / b'``.

    >>> from surrogate.control.motor import MotorLine
    >>> c = rate_capacity(100.0, 0.002, 0.05, 0.0028, 10.0, MotorLine(22.5, 240.0, 1.2))
    >>> round(c["up"], 3), round(c["down_reverse"], 3), round(c["down_stop"], 3)
    (5.6, 13.6, 4.0)
    """
    w_nl = 1.0 / motor.inv_w0
    up_w = min(max(w_nl - w0_rad_s, 0.0), 4.0 * motor.lim * airborne_s / b_eff)
    cap_down = 4.0 * motor.brake * airborne_s / b_eff
    k = a / inertia
    return {"up": k * up_w, "down_reverse": k * min(w0_rad_s + w_nl, cap_down),
            "down_stop": k * min(max(w0_rad_s, 0.0), cap_down)}


def angle_capacity(w0_rad_s, a, inertia, b_eff, airborne_s, motor, dt_s=1e-4) -> dict:
    """Largest nose-up and nose-down landing-angle corrections (rad) any law can make in
    ``airborne_s``: ``(a / I) ∫ (ω̄ − ω̄_0) dt`` with ω̄ driven at the line's highest
    (lowest) torque at its speed (explicit Euler at ``dt_s``).

    >>> from surrogate.control.motor import MotorLine
    >>> c = angle_capacity(100.0, 0.002, 0.05, 0.0028, 0.1, MotorLine(22.5, 240.0, 1.2))
    >>> 0.0 < c["up"] < 0.04 * 140.0 * 0.1, c["down"] < 0.0
    (True, True)
    """
    n = max(1, int(math.ceil(airborne_s / dt_s)))
    h = airborne_s / n
    out = {}
    for name, side in (("up", 1), ("down", 0)):
        w, area = float(w0_rad_s), 0.0
        for _ in range(n):
            tau = motor.bounds(w)[side]
            w_next = w + h * 4.0 * tau / b_eff
            area += 0.5 * h * ((w - w0_rad_s) + (w_next - w0_rad_s))
            w = w_next
        out[name] = a / inertia * area
    return out


def band_label(lo: float, hi: float, unit: str) -> str:
    """``"25-50 %"`` style label of a band."""
    return f"{lo:g}-{hi:g} {unit}"


def in_band(x, lo: float, hi: float, last: bool) -> np.ndarray:
    """``lo <= x < hi`` (``<= hi`` for the last band)."""
    x = np.asarray(x, float)
    return (x >= lo) & ((x <= hi) if last else (x < hi))


def _setup(run: str):
    """(config without its own law, table, flight-law factory) of a run, cached per process."""
    if run not in _CACHE:
        from surrogate.control import flight_law_of
        from surrogate.optimise import read_table
        from surrogate.sim.config import load_sim_config

        cfg = load_sim_config(Path(run) / "flight" / "simulator.toml")
        cfg = dataclasses.replace(cfg, flight=dataclasses.replace(cfg.flight, enabled=False))
        table = read_table(Path(run) / "optimise" / "table.csv")
        _CACHE[run] = (cfg, table, lambda: flight_law_of(table))
    return _CACHE[run]


def simulate_setting(job: tuple) -> dict:
    """One closed-loop crossing at a fixed climb setting with the table's flight law, and
    its take-off state."""
    from surrogate.control import ControllerSpec, TableController
    from surrogate.sim import validate_trial
    from surrogate.sim.metrics import compute_metrics
    from surrogate.sim.stepper import run_trial

    run, k, vc, ho, cav, tau, cav_max = job
    cfg, _table, law = _setup(run)
    spec = ControllerSpec(table_sha256="grid", lookup="fixed", initial_cav_ns_mm=cav_max)
    trial = validate_trial(ho, vc, cav_max, None, cfg)
    traj = run_trial(trial, cfg, controller=TableController(
        spec, FixedLookup(cav, tau), cfg.drive, trial.vc_m_s,
        wheel_radius_m=cfg.vehicle.wheel_radius_m, flight_law=law()))
    row = compute_metrics(traj)
    out = {"k": k, "cav_ns_mm": cav, "tau_nm": tau}
    out.update({c: row[c] for c in ("status", "tipped_over", "lands_on_wheels",
                                    "landing_pitch_deg", "max_abs_pitch_deg", "airborne_s",
                                    "landing_s", "pitch_rate_flight_rad_s")})
    out.update(_takeoff_state(traj, row))
    return out


def _takeoff_state(traj, row) -> dict:
    """Take-off pitch (nose-up), ω̄_0, I, the held-wheel pitch rate and landing pitch, and
    when the chassis first passed the tip-over pitch."""
    from surrogate.sim.flightmetrics import angular_momentum, pitch_inertia

    t, th = traj["t"], traj["theta"]
    tip = math.radians(traj.config.solver.tip_over_pitch_deg)
    over = np.flatnonzero(np.abs(th) > tip)
    out = {"theta0_rad": math.nan, "q0_rad_s": math.nan, "w0_rad_s": math.nan,
           "inertia_kg_m2": math.nan, "theta_free_rad": math.nan, "law_rad": math.nan,
           "first_tip_s": float(t[over[0]]) if over.size else math.nan,
           "takeoff_s": math.nan}
    air = row["airborne_s"]
    if not (math.isfinite(row["landing_s"]) and math.isfinite(air) and air > 0.0):
        return out
    ia = int(np.argmin(np.abs(t - (row["landing_s"] - air))))
    il = int(np.argmin(np.abs(t - row["landing_s"])))
    a, _b = spin_coefficients(traj.config.vehicle, traj.config.drive)
    inertia = pitch_inertia(traj, ia)
    wbar = 0.5 * (traj["wf"][ia:il + 1] + traj["wr"][ia:il + 1])
    dw = wbar - wbar[0]
    law = a / inertia * float(np.sum(0.5 * (dw[1:] + dw[:-1]) * np.diff(t[ia:il + 1])))
    out.update(theta0_rad=float(-th[ia]), w0_rad_s=float(wbar[0]), inertia_kg_m2=inertia,
               q0_rad_s=-(angular_momentum(traj, ia) - a * float(wbar[0])) / inertia,
               theta_free_rad=float(-th[il]) - law, law_rad=law, takeoff_s=float(t[ia]))
    return out


def _pct(d: dict) -> str:
    return f"{100 * d['fraction']:5.1f} % [{100 * d['lo']:.1f}, {100 * d['hi']:.1f}]"


def _rates_line(label, n, tab, base, best, name="best grid") -> str:
    from surrogate.verify.frames import fraction

    fb, ft, fg = fraction(base), fraction(tab), fraction(best)

    def ratio(x):
        return f"{x['fraction'] / fb['fraction']:.2f}x" if fb["fraction"] else "  -  "

    return (f"{label:14s} n {n:3d}  table {_pct(ft)} ({ratio(ft)})  baseline {_pct(fb)}  "
            f"{name} {_pct(fg)} ({ratio(fg)})")


def _settings(run_dir: Path, n_cav: int, n_tau: int, table) -> list:
    fits = json.loads((run_dir / "fit" / "fits.json").read_text())
    lo, hi = fits["design_box"]["tau_nm"]
    damper = table.meta.get("config", {}).get("damper", {})
    cavs = np.linspace(damper["cav_min_ns_mm"], damper["cav_max_ns_mm"], n_cav)
    taus = [None] + [float(x) for x in np.linspace(lo, hi, n_tau)]
    return [(float(c), t) for c in cavs for t in taus]


def _points(run_dir: Path, df, table, cfg):
    """The verification's points as drawn (the CSV's are rounded), checked against it."""
    from surrogate.verify.points import verify_points

    summary = json.loads((run_dir / "verify" / "verify.summary.json").read_text())
    vc, ho = verify_points(table, int(summary["n_points"]), int(summary["seed"]),
                           cfg.vehicle.wheel_radius_m)
    if not (np.allclose(vc, df["vc_m_s"], rtol=1e-8) and np.allclose(ho, df["ho_m"],
                                                                      rtol=1e-8)):
        raise SystemExit("the verification's points do not match verify.csv")
    return vc, ho


def _print_rates(df, saved_pts, r) -> np.ndarray:
    tab = df["tipped_over"].to_numpy(bool)
    base = df["tipped_over_baseline"].to_numpy(bool)
    best = tab.copy()
    best[list(saved_pts)] = False
    print(_rates_line("all points", len(df), tab, base, best))
    if "tipped_over_law" in df:
        from surrogate.verify.frames import fraction

        print(f"{'':14s} baseline climb + law (verify's law arm) "
              f"{_pct(fraction(df['tipped_over_law'].to_numpy(bool)))}")
    hpct = 100.0 * df["ho_m"].to_numpy(float) / r
    for i, (lo, hi) in enumerate(HO_BANDS_PCT):
        m = in_band(hpct, lo, hi, i == len(HO_BANDS_PCT) - 1)
        print(_rates_line(f"hO {band_label(lo, hi, '%r')}", int(m.sum()), tab[m], base[m],
                          best[m]))
    vc = df["vc_m_s"].to_numpy(float)
    for i, (lo, hi) in enumerate(VC_BANDS_M_S):
        m = in_band(vc, lo, hi, i == len(VC_BANDS_M_S) - 1)
        print(_rates_line(f"vc {band_label(lo, hi, 'm/s')}", int(m.sum()), tab[m], base[m],
                          best[m]))
    return best


def _print_savers(results, tipped_idx) -> set:
    saved, hold_only, const_only = set(), 0, 0
    per_setting: dict = {}
    for k in tipped_idx:
        ok = [r for r in results[k] if r["status"] == "ok" and not r["tipped_over"]]
        if not ok:
            continue
        saved.add(k)
        hold = any(r["tau_nm"] is None for r in ok)
        const = any(r["tau_nm"] is not None for r in ok)
        hold_only += hold and not const
        const_only += const and not hold
        for r in ok:
            key = (r["cav_ns_mm"], r["tau_nm"])
            per_setting[key] = per_setting.get(key, 0) + 1
    print(f"tipped points saved by some grid setting: {len(saved)} of {len(tipped_idx)}; "
          f"only by hold-speed {hold_only}, only by a constant torque {const_only}, "
          f"by both {len(saved) - hold_only - const_only}")
    top = sorted(per_setting.items(), key=lambda kv: -kv[1])[:8]
    for (cav, tau), n in top:
        pol = "hold-speed" if tau is None else f"tau {tau:+.3f} N m"
        print(f"  c_AV {cav:.2f} N s/mm, {pol:16s} saves {n:3d}")
    return saved


def _bound(results, unsaved, cfg) -> None:
    from surrogate.control.motor import MotorLine

    a, b = spin_coefficients(cfg.vehicle, cfg.drive)
    motor = MotorLine.from_drive(cfg.drive)
    print(f"drive: stall {motor.tau0:.3g} N m, no-load {1 / motor.inv_w0:.1f} rad/s, current "
          f"limit {motor.lim:g} N m, brake {motor.brake:g} N m per wheel; a = 4 I_w + s G I_r "
          f"= {a:.4g} kg m2, b = 4 I_w + G2 I_r = {b:.4g} kg m2")
    counts = {"before take-off": 0, "no flight": 0, "rate out": 0, "rate in": 0,
              "angle out": 0, "angle in": 0}
    for k in sorted(unsaved):
        tag = _bound_line(k, _most_favourable(results[k], a, b, motor), a, b, motor)
        for key in tag:
            counts[key] += 1
    n = len(unsaved)
    print(f"unsaved {n}: tipped before take-off {counts['before take-off']}, no flight "
          f"{counts['no flight']}; rate check: beyond the drive {counts['rate out']}, within "
          f"{counts['rate in']}; angle check: beyond {counts['angle out']}, within "
          f"{counts['angle in']}")


def _excess_rad(r, a, b, motor) -> float:
    """How far (rad) the landing-angle correction a trial needs lies beyond the drive's
    capacity (<= 0: within; inf: no flight, or tipped before take-off)."""
    if not math.isfinite(r["theta_free_rad"]) or (
            math.isfinite(r["first_tip_s"]) and not r["first_tip_s"] > r["takeoff_s"]):
        return math.inf
    inertia = r["inertia_kg_m2"]
    ac = angle_capacity(r["w0_rad_s"], a, inertia, b - a * a / inertia, r["airborne_s"], motor)
    need = -r["theta_free_rad"]
    return max(need - ac["up"], ac["down"] - need)


def _most_favourable(trials, a, b, motor) -> dict:
    """The grid trial whose needed correction lies least beyond the drive (ties: smallest
    ``max |pitch|``)."""
    return min(trials, key=lambda r: (_excess_rad(r, a, b, motor), r["max_abs_pitch_deg"]))


def _bound_line(k, r, a, b, motor) -> list:
    pol = "hold" if r["tau_nm"] is None else f"{r['tau_nm']:+.2f}"
    head = (f"  point {k:3d} best c_AV {r['cav_ns_mm']:.2f} {pol:5s} max|pitch| "
            f"{r['max_abs_pitch_deg']:6.1f} deg")
    if math.isfinite(r["first_tip_s"]) and not (r["first_tip_s"] > r["takeoff_s"]):
        print(f"{head}: tips before take-off (or without a flight)")
        return ["before take-off"]
    if not math.isfinite(r["theta0_rad"]):
        print(f"{head}: no flight recorded")
        return ["no flight"]
    T, th0, q0, w0, inertia = (r[c] for c in ("airborne_s", "theta0_rad", "q0_rad_s",
                                              "w0_rad_s", "inertia_kg_m2"))
    b_eff = b - a * a / inertia
    free = r["theta_free_rad"]
    need_rate = -free / T
    rc = rate_capacity(w0, a, inertia, b_eff, T, motor)
    ac = angle_capacity(w0, a, inertia, b_eff, T, motor)
    rate_ok = -rc["down_reverse"] <= need_rate <= rc["up"]
    angle_ok = ac["down"] <= -free <= ac["up"]
    print(f"{head}: theta0 {math.degrees(th0):+6.1f} deg, q0 {q0:+6.2f} rad/s, T "
          f"{1e3 * T:4.0f} ms, w0 {w0:5.1f} rad/s, I {inertia:.4f}; law "
          f"{math.degrees(r['law_rad']):+6.1f} deg, wheels held: lands at "
          f"{math.degrees(free):+7.1f} deg; need dq {need_rate:+6.2f} rad/s (I dq "
          f"{inertia * need_rate:+.4f} N m s) vs [-{rc['down_reverse']:.2f} "
          f"(stop -{rc['down_stop']:.2f}), +{rc['up']:.2f}]; need dtheta "
          f"{math.degrees(-free):+7.1f} deg vs [{math.degrees(ac['down']):+.1f}, "
          f"{math.degrees(ac['up']):+.1f}]")
    return ["rate in" if rate_ok else "rate out", "angle in" if angle_ok else "angle out"]


def _setting_arg(text: str) -> tuple:
    """``"1.9:hold"`` or ``"1.9:-0.75"``: (c_AV N s/mm, τ N m or None)."""
    cav, _, tau = text.partition(":")
    return float(cav), (None if tau in ("", "hold") else float(tau))


def _uniform(run_dir, df, vc, ho, cav_max, settings, n_jobs, r) -> None:
    """One setting at every point (a climb that ignores vc and hO), with the table's law."""
    jobs = [(str(run_dir), k, float(vc[k]), float(ho[k]), c, t, cav_max)
            for c, t in settings for k in range(len(vc))]
    with ProcessPoolExecutor(n_jobs) as pool:
        rows = list(pool.map(simulate_setting, jobs, chunksize=4))
    base = df["tipped_over_baseline"].to_numpy(bool)
    tab = df["tipped_over"].to_numpy(bool)
    hpct = 100.0 * df["ho_m"].to_numpy(float) / r
    for i, (c, t) in enumerate(settings):
        part = rows[i * len(vc):(i + 1) * len(vc)]
        tip = np.array([q["tipped_over"] or q["status"] != "ok" for q in part])
        pol = "hold" if t is None else f"{t:+.3f} N m"
        name = f"c_AV {c:.2f} {pol}"
        print(_rates_line("everywhere", len(tip), tab, base, tip, name))
        mixed = tab.copy()
        for j, (lo, hi) in enumerate(HO_BANDS_PCT[1:], start=1):
            m = in_band(hpct, lo, hi, j == len(HO_BANDS_PCT) - 1)
            print(_rates_line(f"  hO {band_label(lo, hi, '%r')}", int(m.sum()), tab[m],
                              base[m], tip[m], name))
            if tip[m].sum() < tab[m].sum():
                mixed[m] = tip[m]
        print(_rates_line("table, this in", len(tip), tab, base, mixed, "the hO bands where "
                          "it tips less"))


def main(argv=None) -> None:
    import pandas as pd

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("run_dir", nargs="?",
                   default=str(Path(__file__).resolve().parents[1] / "runs" / "paper"))
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--cav-levels", type=int, default=5)
    p.add_argument("--tau-levels", type=int, default=5)
    p.add_argument("--points", type=int, default=None,
                   help="only the first N tipped points (a quick look; the others count as "
                   "tipping)")
    p.add_argument("--uniform", type=_setting_arg, action="append", default=[],
                   metavar="CAV:TAU", help="also simulate this setting at every point "
                   "(TAU a torque in N m or 'hold'); repeatable")
    p.add_argument("--no-grid", action="store_true", help="only the --uniform settings")
    args = p.parse_args(argv)
    run_dir = Path(args.run_dir).resolve()
    t0 = time.perf_counter()
    df = pd.read_csv(run_dir / "verify" / "verify.csv")
    cfg, table, _law = _setup(str(run_dir))
    vc, ho = _points(run_dir, df, table, cfg)
    cav_max = float(table.meta["config"]["damper"]["cav_max_ns_mm"])
    if args.uniform:
        _uniform(run_dir, df, vc, ho, cav_max, args.uniform, args.jobs,
                 cfg.vehicle.wheel_radius_m)
    if args.no_grid:
        print(f"wall time {time.perf_counter() - t0:.0f} s")
        return
    settings = _settings(run_dir, args.cav_levels, args.tau_levels, table)
    tipped = list(np.flatnonzero(df["tipped_over"].to_numpy(bool)))[:args.points]
    jobs = [(str(run_dir), int(k), float(vc[k]), float(ho[k]), c, t, cav_max)
            for k in tipped for c, t in settings]
    print(f"run {run_dir}: {len(df)} points, {len(tipped)} tipped with the table; grid "
          f"{args.cav_levels} c_AV x (hold-speed + {args.tau_levels} tau) = {len(settings)} "
          f"settings, {len(jobs)} trials, {args.jobs} processes")
    results: dict = {int(k): [] for k in tipped}
    with ProcessPoolExecutor(args.jobs) as pool:
        for i, r in enumerate(pool.map(simulate_setting, jobs, chunksize=4)):
            results[r["k"]].append(r)
            if (i + 1) % 250 == 0:
                print(f"  {i + 1} of {len(jobs)} trials, {time.perf_counter() - t0:.0f} s",
                      file=sys.stderr, flush=True)
    sim_s = time.perf_counter() - t0
    saved = _print_savers(results, tipped)
    _print_rates(df, saved, cfg.vehicle.wheel_radius_m)
    _bound(results, sorted(set(tipped) - saved), cfg)
    print(f"wall time {time.perf_counter() - t0:.0f} s (trials {sim_s:.0f} s)")


if __name__ == "__main__":
    main()
