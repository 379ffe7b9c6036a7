"""The ballistic phase's metrics against physics: the angular momentum about the CoM is
fixed in flight, wheel torque only trades it between the wheels and the chassis."""

import math

import numpy as np
import pytest

from surrogate.sim import SimConfig, simulate
from surrogate.sim.flightmetrics import (
    _about_com,
    _bodies,
    _spin_coeffs,
    _touchdown_peak,
    angular_momentum,
    pitch_inertia,
)
from surrogate.sim.metrics import compute_metrics
from surrogate.sim.stepper import Trial, run_trial

WR = 0.0745


class _Torque:
    """An open-loop controller whose wheel torque is ``law(t)`` (0 N m by default)."""

    detection_distance_m = -math.inf
    damper_time_constant_s = 0.0
    initial_cav_ns_mm = 1.6

    def __init__(self, law=lambda t: 0.0):
        self.law = law

    def decide(self, vc_m_s, ho_m):
        raise RuntimeError("never called")

    def wheel_torque(self, t_s, climbing, rim_speed_m_s, dt_s):
        return self.law(t_s)


def _flight(traj, row):
    t = traj["t"]
    il = int(np.searchsorted(t, row["landing_s"]))
    ia = int(np.searchsorted(t, row["landing_s"] - row["airborne_s"] - 1e-12))
    return ia, il


def _ground_speed(traj, ia):
    _, vc = _about_com(*_bodies(traj, ia)[:3])
    return vc[0] / WR


CASES = [(0.25, 9.0), (0.5, 15.0), (0.9, 12.0)]


@pytest.fixture(scope="module", params=CASES, ids=[f"{h}wr-{v:g}" for h, v in CASES])
def coasting(request):
    """A crossing with no wheel torque at all: in flight the wheels coast."""
    h, v = request.param
    traj = run_trial(Trial(h * WR, v, 1.6), SimConfig(), controller=_Torque())
    return traj, compute_metrics(traj)


def test_the_angular_momentum_is_fixed_from_take_off_to_landing(coasting):
    traj, row = coasting
    ia, il = _flight(traj, row)
    L = np.array([angular_momentum(traj, i) for i in range(ia, il)])
    assert np.ptp(L) <= 1e-3 * np.max(np.abs(L))


def test_the_flight_rate_is_the_mean_rate_within_the_wheels_mismatch(coasting):
    """In flight L = I(t) θ̇(t) + K ω̄(t) + L_s(t) (K = 4 I_w + s G I_r, L_s the
    suspension's motion relative to the chassis), and the metric is
    M = (L − K ω_g) / I(t_a). So θ̇(t) − M = K (ω_g − ω̄(t)) / I(t)
    + M (I(t_a) − I(t)) / I(t) − L_s(t) / I(t): the chassis' mean rate over the flight
    is M to within the wheels' speed mismatch K max|ω̄ − ω_g| / min I, the change of
    the pitch inertia as the suspension extends |M| max|ΔI| / min I, and the
    suspension's own momentum (it ends where it started relative to the chassis, to
    0.02 rad/s here)."""
    traj, row = coasting
    ia, il = _flight(traj, row)
    m, mean = row["pitch_rate_flight_rad_s"], row["pitch_rate_flight_mean_rad_s"]
    k = _spin_coeffs(traj.config)[1]
    wbar = 0.5 * (traj["wf"][ia:il] + traj["wr"][ia:il])
    inertia = np.array([pitch_inertia(traj, i) for i in np.linspace(ia, il - 1, 100, dtype=int)])
    mismatch = k * np.max(np.abs(wbar - _ground_speed(traj, ia))) / inertia.min()
    pose = abs(m) * np.ptp(inertia) / inertia.min()
    assert abs(m - mean) <= mismatch + pose + 0.02
    # the take-off mismatch alone is the leading term: the wheels coast at their speed
    w0 = 0.5 * (traj["wf"][ia] + traj["wr"][ia])
    assert abs(m - mean) < 3.0 * k * abs(w0 - _ground_speed(traj, ia)) / inertia[0] + pose


def test_torque_in_flight_moves_the_chassis_rate_not_the_metric():
    """A +1 N m pulse 80 ms into the flight: the metric (at take-off) is the coasting
    run's, the total angular momentum is unchanged, and the chassis' rate changes by
    −(Σ I_w Δω + s G I_r Δω̄) / I (its change beyond the coasting run's)."""
    cfg = SimConfig()
    trial = Trial(0.25 * WR, 12.0, 1.6)
    base = run_trial(trial, cfg, controller=_Torque())
    row0 = compute_metrics(base)
    ta = row0["landing_s"] - row0["airborne_s"]
    a, b = ta + 0.08, ta + 0.11
    traj = run_trial(trial, cfg, controller=_Torque(lambda t: 1.0 if a <= t < b else 0.0))
    row = compute_metrics(traj)
    assert row["pitch_rate_flight_rad_s"] == row0["pitch_rate_flight_rad_s"]
    assert row["landing_s"] > b + 0.05
    t = traj["t"]
    before = np.flatnonzero((t >= a - 0.02) & (t < a))
    after = np.flatnonzero((t >= b + 0.01) & (t < b + 0.03))
    L = [angular_momentum(traj, i) for i in np.r_[before, after]]
    assert np.ptp(L) <= 1e-3 * max(map(abs, L))

    def change(run, name):
        """The change of ``name`` across the pulse (dt-weighted means of the windows)."""
        tt, dt = run["t"], run["dt"]
        sel = [(tt >= a - 0.02) & (tt < a), (tt >= b + 0.01) & (tt < b + 0.03)]
        m0, m1 = (float(np.average(run[name][s], weights=dt[s])) for s in sel)
        return m1 - m0

    # less the coasting run's own drift over the same windows (the suspension settling)
    dwf, dwr, dthd = (change(traj, k) - change(base, k) for k in ("wf", "wr", "theta_dot"))
    assert dwf > 20.0 and dwr > 20.0
    v, d = cfg.vehicle, cfg.drive
    exchange = 2 * v.wheel_inertia_kg_m2 * (dwf + dwr) + \
        d.gear_direction * d.gear_ratio * d.rotor_inertia_kg_m2 * 0.5 * (dwf + dwr)
    expected = -exchange / pitch_inertia(traj, int(after[0]))
    # to 3 %: the new rate also loads the suspension differently, so the pose (and the
    # pitch inertia) evolves a little apart from the coasting run's
    assert dthd == pytest.approx(expected, rel=0.03)


def test_a_crossing_without_flight_has_no_flight_metrics():
    row = simulate(0.9 * WR, 3.0, 1.6).row
    assert row["status"] == "ok" and row["airborne_s"] == 0.0
    for key in ("pitch_rate_flight_rad_s", "pitch_rate_flight_mean_rad_s",
                "touchdown_accel_peak_m_s2"):
        assert math.isnan(row[key])
    assert row["flight_active_s"] == 0.0


def test_the_touchdown_peak_is_a_1_khz_accelerometer():
    t = np.arange(0.0, 0.2, 1e-4)
    landing = 0.1
    # falling at 2 m/s, stopped at 500 m/s^2 over 4 ms from the landing
    vz = np.where(t < landing, -2.0, np.minimum(-2.0 + 500.0 * (t - landing), 0.0))
    il = int(np.searchsorted(t, landing))
    assert _touchdown_peak({"t": t, "vz": vz}, il) == pytest.approx(500.0)
    # a 0.3 ms spike of 3000 m/s^2 is seen as its mean over its millisecond
    vz = np.where(t < landing, -1.0, np.minimum(-1.0 + 3000.0 * (t - landing), -0.1))
    assert _touchdown_peak({"t": t, "vz": vz}, il) == pytest.approx(900.0)
    assert math.isnan(_touchdown_peak({"t": t[: il + 5], "vz": vz[: il + 5]}, il))
