"""The drive in the simulator: the motor line on flat ground, the refusal of a speed the
drive cannot reach, and the angular momentum of the drivetrain in flight."""

import dataclasses
import math

import numpy as np
import pybullet as p
import pytest

import surrogate.sim.stepper as stepper
from surrogate.control.motor import MotorLine
from surrogate.control.speed import SpeedController
from surrogate.errors import InputError
from surrogate.sim import SimConfig, simulate, validate_trial
from surrogate.sim.config import ObstacleConfig, SolverConfig
from surrogate.sim.contact import ContactLaw
from surrogate.sim.model import JOINTS, VehicleGeometry, build_vehicle
from surrogate.sim.stepper import Trial, run_trial

WR = 0.0745


class _Drive:
    """An open-loop controller with its own torque law (``law(t, rim_speed, dt)``)."""

    detection_distance_m = -math.inf
    damper_time_constant_s = 0.0
    initial_cav_ns_mm = 1.6

    def __init__(self, law):
        self.law = law

    def decide(self, vc_m_s, ho_m):
        raise RuntimeError("never called")

    def wheel_torque(self, t_s, climbing, rim_speed_m_s, dt_s):
        return self.law(t_s, rim_speed_m_s, dt_s)


def _flat(max_time_s, **solver):
    """The default vehicle with the obstacle out of reach for the whole run."""
    return SimConfig(obstacle=ObstacleConfig(run_in_s=10.0),
                     solver=SolverConfig(max_time_s=max_time_s, **solver))


def test_defaults_are_the_documented_drive_class():
    d = SimConfig().drive
    kv, volts, gear = 2200.0, 14.8, 14.0
    assert d.no_load_speed_rad_s == pytest.approx(kv * volts * 2 * math.pi / 60 / gear)
    kt = 60.0 / (2 * math.pi * kv)
    assert d.motor_torque_limit_nm == pytest.approx(kt * 79.0 * gear / 4, rel=2e-3)
    assert d.stall_torque_nm == pytest.approx(kt * volts / 0.010 * gear / 4)
    assert 0.75 <= 15.0 / d.no_load_rim_speed_m_s(WR) <= 0.85
    assert d.reflected_inertia_kg_m2 == pytest.approx(gear**2 * d.rotor_inertia_kg_m2)


def test_flat_ground_run_up_saturates_on_the_motor_line():
    cfg = _flat(1.2)
    d = cfg.drive
    pi = SpeedController(d, 1.5 * d.no_load_rim_speed_m_s(WR), wheel_radius_m=WR)
    traj = run_trial(Trial(0.5 * WR, 12.0, 1.6), cfg,
                     controller=_Drive(lambda t, v, dt: pi.wheel_torque(t, False, v, dt)))
    m = MotorLine.from_drive(d)
    wf, wr, tf, tr = traj["wf"], traj["wr"], traj["tau_front"], traj["tau_rear"]
    # the PI asks for more than the line gives: its command is the line's top at the mean
    # wheel speed, and each axle gets at most the line's top at its own speed
    top_mean = np.array([m.bounds(x)[1] for x in 0.5 * (wf + wr)])
    for w, tau in ((wf, tf), (wr, tr)):
        assert np.allclose(tau, np.minimum(top_mean, [m.bounds(x)[1] for x in w]), atol=1e-9)
    assert np.all(wf < d.no_load_speed_rad_s) and np.all(wr < d.no_load_speed_rad_s)
    # the wheels approach the no-load speed, where the line meets zero demand from the
    # flat ground (no rolling loss): within 1 % by the end, and the torque with them
    assert wf[-1] > 0.99 * d.no_load_speed_rad_s and wr[-1] > 0.99 * d.no_load_speed_rad_s
    assert tf[-1] < 0.01 * d.stall_torque_nm
    # it passed through the current-limit region on the way
    assert np.any(np.isclose(tf, d.motor_torque_limit_nm))


def test_holds_15_m_s_on_flat_ground_with_the_default_drive():
    cfg = _flat(1.5)
    pi = SpeedController(cfg.drive, 15.0, wheel_radius_m=WR)
    traj = run_trial(Trial(0.5 * WR, 11.0, 1.6), cfg,
                     controller=_Drive(lambda t, v, dt: pi.wheel_torque(t, False, v, dt)))
    t = traj["t"]
    late = t > t[-1] - 0.3
    rim = 0.5 * WR * (traj["wf"] + traj["wr"])
    assert np.max(np.abs(rim[late] / 15.0 - 1.0)) < 0.01
    assert np.max(np.abs(traj["vx"][late] / 15.0 - 1.0)) < 0.01


def test_a_speed_beyond_the_drive_is_refused():
    cfg = SimConfig()
    v_max = cfg.drive.no_load_rim_speed_m_s(WR)
    with pytest.raises(InputError, match=r"vc_m_s must be below the drive's no-load rim "
                       r"speed 18\.14 m/s .*got 19\.95.*raise drive\.no_load_speed_rad_s"):
        validate_trial(0.5 * WR, 1.1 * v_max, 1.6, None, cfg)
    with pytest.raises(InputError, match="no-load rim speed"):
        simulate(0.5 * WR, 1.1 * v_max, 1.6)
    validate_trial(0.5 * WR, 15.0, 1.6, None, cfg)


# --- angular momentum in flight ------------------------------------------------------

def _true_momentum(cfg, client, body, traj):
    """Total angular momentum about the CoM (about +y) of each sample, with the rotor
    as I_r (θ̇ + s G ω̄), and the whole vehicle's pitch inertia per unit θ̇ (rigid).

    The two planar guides (1e-4 kg links that translate with the chassis and that the
    world keeps from turning) are not the vehicle: left out."""
    v, d = cfg.vehicle, cfg.drive
    masses = [p.getDynamicsInfo(body, j, physicsClientId=client)[0] for j in range(13)]
    masses[JOINTS["x"]] = masses[JOINTS["z"]] = 0.0
    spin = [0.0, 0.0, v.chassis_pitch_inertia_kg_m2] + [1e-6] * 10
    for name in ("fl_wheel", "fr_wheel", "rl_wheel", "rr_wheel"):
        spin[JOINTS[name]] = v.wheel_inertia_kg_m2
    m_tot = sum(masses)
    g, s, ir = d.gear_ratio, d.gear_direction, d.rotor_inertia_kg_m2

    def momentum(state):
        names = {"x": 0, "z": 1, "pitch": 2, "fl_long": 3, "fl_vert": 4, "fl_wheel": 5,
                 "fr_long": 3, "fr_vert": 4, "fr_wheel": 5, "rl_vert": 6, "rl_wheel": 7,
                 "rr_vert": 6, "rr_wheel": 7}
        for name, k in names.items():
            p.resetJointState(body, JOINTS[name], 0.0 if "wheel" in name else state[k][0],
                              state[k][1], physicsClientId=client)
        ls = p.getLinkStates(body, list(range(13)), computeLinkVelocity=1,
                             computeForwardKinematics=1, physicsClientId=client)
        pos = np.array([s_[0] for s_ in ls])
        vel = np.array([s_[6] for s_ in ls])
        wy = np.array([s_[7][1] for s_ in ls])
        rc = masses @ pos / m_tot
        vc = masses @ vel / m_tot
        rr, vv = pos - rc, vel - vc
        orbital = float(np.sum(np.asarray(masses) * (rr[:, 2] * vv[:, 0] - rr[:, 0] * vv[:, 2])))
        wbar = 0.5 * (state[5][1] + state[7][1])
        return orbital + float(np.dot(spin, wy)) + ir * (wy[2] + s * g * wbar)

    cols = ("x", "z", "theta", "qfx", "qfz", "wf", "qrz", "wr")
    vels = ("vx", "vz", "theta_dot", "vfx", "vfz", "wf", "vrz", "wr")
    out = []
    for i in range(len(traj["t"])):
        state = [(traj[c][i], traj[w][i]) for c, w in zip(cols, vels, strict=True)]
        out.append(momentum(state))
    # rigid pitch inertia: unit pitch rate, nothing else moving (at the last sample)
    last = [(traj[c][-1], 0.0) for c in cols]
    last[2] = (last[2][0], 1.0)
    return np.array(out), momentum(last)


PULSES = ((0.10, 0.13, 1.0), (0.25, 0.28, -1.0))


def _pulses(t, v, dt):
    for a, b, tau in PULSES:
        if a <= t < b:
            return tau
    return 0.0


@pytest.fixture(scope="module")
def flight():
    """A flight at 10 m/s, 0.5 m above the ground with the springs at free length and no
    gravity (so nothing but the drive acts), torque pulses on the wheels."""
    cfg = _flat(0.4, flight_step_multiple=1)
    original = stepper._initial_state

    def high(*args):
        init = original(*args)
        init["z"] = (init["z"][0] + 0.5, 0.0)
        return init

    mp = pytest.MonkeyPatch()
    mp.setattr(stepper, "_initial_state", high)
    mp.setattr(stepper, "GRAVITY_M_S2", 0.0)
    try:
        traj = run_trial(Trial(0.5 * WR, 10.0, 1.6), cfg, controller=_Drive(_pulses),
                         start_unloaded=True)
    finally:
        mp.undo()
    client = p.connect(p.DIRECT)
    try:
        geom = VehicleGeometry.from_config(cfg, ContactLaw.from_config(cfg.contact))
        body = build_vehicle(client, cfg, geom)
        L, i_pitch = _true_momentum(cfg, client, body, traj)
    finally:
        p.disconnect(client)
    return cfg, traj, L, i_pitch


def _owed(cfg, traj):
    """c (ω̄_k − ω̄_(k−1)): the chassis impulse the one-step-late correction still owes at
    each sample (surrogate.sim.drivetrain)."""
    d = cfg.drive
    c = (d.gear_ratio**2 - d.gear_direction * d.gear_ratio) * d.rotor_inertia_kg_m2
    wbar = 0.5 * (traj["wf"] + traj["wr"])
    return c * np.diff(wbar, prepend=wbar[0])


def _windows(t, keep):
    """Relative spread of each 0.1 s window (every 0.05 s) of the samples kept."""
    for start in np.arange(0.0, t[-1] - 0.1 + 1e-9, 0.05):
        yield start, keep & (t >= start) & (t <= start + 0.1)


def test_total_angular_momentum_is_constant_in_flight(flight):
    cfg, traj, L, _ = flight
    t = traj["t"]
    assert np.all(traj["airborne"] > 0.5)
    assert np.ptp(traj["wf"]) > 30.0  # the pulses did spin the wheels
    scale = np.max(np.abs(L))
    # with the impulse still owed, the momentum is constant through the pulses
    booked = L + _owed(cfg, traj)
    for start, win in _windows(t, np.ones_like(t, dtype=bool)):
        assert np.ptp(booked[win]) / scale <= 1e-6, start
    # the true momentum itself, 10 ms after the end of each pulse and outside them (in a
    # pulse it lags by one step's c dω̄, 3.5e-4 of it here, repaid the step after)
    quiet = np.ones_like(t, dtype=bool)
    for a, b, _ in PULSES:
        quiet &= ~((t >= a) & (t < b + 0.01))
    for start, win in _windows(t, quiet):
        assert np.ptp(L[win]) / scale <= 1e-6, start


def test_the_package_momentum_is_pybullets(flight):
    """surrogate.sim.flightmetrics computes the same momentum (with the impulse still
    owed) and the same rigid pitch inertia from the record alone, without pybullet; and
    the flight's pitch rate at ground speed stays put through the pulses."""
    from surrogate.sim.flightmetrics import (
        _about_com,
        _bodies,
        _spin_coeffs,
        angular_momentum,
        pitch_inertia,
    )

    cfg, traj, L, i_pitch = flight
    n = len(traj["t"])
    ours = np.array([angular_momentum(traj, i) for i in range(n)])
    assert np.max(np.abs(ours - (L + _owed(cfg, traj)))) <= 1e-9 * np.max(np.abs(L))
    assert pitch_inertia(traj, n - 1) == pytest.approx(i_pitch, rel=1e-9)
    k = _spin_coeffs(cfg)[1]
    rate = []
    for i in range(0, n, 50):
        _, vc = _about_com(*_bodies(traj, i)[:3])
        rate.append((ours[i] - k * vc[0] / WR) / pitch_inertia(traj, i))
    assert np.ptp(rate) <= 1e-3 * np.max(np.abs(traj["theta_dot"]))
    assert np.ptp(traj["theta_dot"]) > 1.0


def test_pitch_rate_change_is_the_analytic_momentum_exchange(flight):
    """Δθ̇ = −(Σ I_w Δω + s G I_r Δω̄) / I_pitch(total), with the rates averaged before and
    after each pulse (the suspension rings a little after it)."""
    cfg, traj, L, i_pitch = flight
    v, d = cfg.vehicle, cfg.drive
    t, thd = traj["t"], traj["theta_dot"]
    bounds = [(0.05, 0.095), (0.18, 0.245), (0.33, 0.395)]

    def mean(x, k):
        lo, hi = bounds[k]
        sel = (t >= lo) & (t <= hi)
        return float(np.average(x[sel], weights=traj["dt"][sel]))

    for k in range(len(PULSES)):
        dwf = mean(traj["wf"], k + 1) - mean(traj["wf"], k)
        dwr = mean(traj["wr"], k + 1) - mean(traj["wr"], k)
        exchange = 2 * v.wheel_inertia_kg_m2 * (dwf + dwr) + \
            d.gear_direction * d.gear_ratio * d.rotor_inertia_kg_m2 * 0.5 * (dwf + dwr)
        expected = -exchange / i_pitch
        assert mean(thd, k + 1) - mean(thd, k) == pytest.approx(expected, rel=0.01)


def test_lumping_without_the_correction_would_be_wrong(flight):
    """The correction is not negligible: the lumped coupling's excess, c Δω̄, is several
    per cent of the wheels' own exchange."""
    cfg, traj, _, _ = flight
    d, v = cfg.drive, cfg.vehicle
    g, s = d.gear_ratio, d.gear_direction
    excess = (g * g - s * g) * d.rotor_inertia_kg_m2
    assert excess / (4 * v.wheel_inertia_kg_m2) > 0.2


LINE_CASES = [(0.9, 0.4, None), (0.25, 6.4, 1.2), (0.5, 1.6, 1.2)]


@pytest.mark.slow
@pytest.mark.parametrize("case", LINE_CASES, ids=[f"{h}wr-{c:g}-{t}" for h, c, t in LINE_CASES])
def test_the_time_step_converges_with_the_motor_line_binding(case):
    """A crossing at 15 m/s with a drive whose no-load rim speed is 15.6 m/s, so that the
    torque runs on the back-EMF line: metrics within 1 % of ten times finer steps (the
    tolerances of tests/sim/test_sim_convergence.py; the mean torque to 1 % of the current
    limit where it is small)."""
    from surrogate.sim.convergence import crossing_error, refined_config

    h, c, tau = case
    base = SimConfig()
    cfg = dataclasses.replace(base, drive=dataclasses.replace(base.drive,
                                                              no_load_speed_rad_s=210.0))
    res = simulate(h * WR, 15.0, c, tau, config=cfg)
    ref = simulate(h * WR, 15.0, c, tau, config=refined_config(cfg))
    assert res.row["status"] == ref.row["status"] == "ok"
    m = MotorLine.from_drive(cfg.drive)
    traj = res.trajectory
    on_line = np.zeros(len(traj["t"]), dtype=bool)
    for axle, w in (("tau_front", "wf"), ("tau_rear", "wr")):
        top = np.array([m.bounds(x)[1] for x in traj[w]])
        on_line |= np.isclose(traj[axle], top) & (top < cfg.drive.motor_torque_limit_nm - 0.1)
    assert traj["dt"][on_line].sum() > 0.005  # the back-EMF line bound for over 5 ms
    assert max(crossing_error(res, ref).values()) <= 0.01
    lim = cfg.drive.motor_torque_limit_nm
    for key, floor in (("t2_s", 0.0), ("delta_ec_j", 0.0), ("dxw_max_m", 0.0),
                       ("landing_s", 0.0), ("speed_loss_m_s", 0.1),
                       ("pitch_rate_t2_rad_s", 3.0), ("tau_mean_nm", lim)):
        a, b = res.row[key], ref.row[key]
        assert abs(a - b) <= 0.01 * max(abs(b), floor), (key, a, b)


def test_the_steps_shortcut_agrees_with_the_motor_line():
    from surrogate.sim.drivetrain import Drivetrain

    drive = Drivetrain(SimConfig())
    (w_lo, w_hi), (t_lo, t_hi) = drive.plain_band_rad_s, drive.plain_torque_nm
    for w in np.linspace(w_lo + 1e-9, w_hi - 1e-9, 101):
        assert drive.motor.bounds(float(w)) == pytest.approx((t_lo, t_hi), abs=1e-12)
    assert drive.motor.bounds(w_hi + 1.0)[1] < t_hi
