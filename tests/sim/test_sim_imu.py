"""The chassis IMU: specific force in the body frame, noise per trial, latency in samples."""

import math

import numpy as np
import pytest

from surrogate.sim.config import SimConfig
from surrogate.sim.flightconfig import ImuConfig
from surrogate.sim.imu import Imu
from surrogate.sim.trajectory import Trial

G = 9.81
TRIAL = Trial(0.02, 9.0, 1.6)


def _imu(trial=TRIAL, **kw):
    return Imu(ImuConfig(**kw), trial, 1.0, G)


def test_level_at_rest_reads_plus_g_and_free_fall_reads_zero():
    imu = _imu()
    assert imu.sample(0.0, 0.0, 5.0, 0.0, 60.0, 61.0) == (0.0, 0.0, 0.0, G, 60.0, 61.0)
    assert imu.sample(0.0, 0.0, 5.0, 0.0, 60.0, 61.0) == pytest.approx((0, 0, 0, G, 60, 61))
    # free fall: the CoG's velocity loses g T per sample: the accelerometer reads nothing
    imu = _imu()
    vz = 1.0
    for _ in range(5):
        out = imu.sample(0.3, 2.0, 4.0, vz, 0.0, 0.0)
        vz -= G * imu.period_s
    assert out[2:4] == pytest.approx((0.0, 0.0), abs=1e-9)


def test_the_specific_force_is_rotated_into_the_body_frame():
    th = math.radians(20.0)  # nose-down
    imu = _imu(sample_rate_hz=500.0)
    imu.sample(th, 0.0, 3.0, 0.0, 0.0, 0.0)
    a = 4.0  # forward acceleration over the sample period
    _, _, fx, fz, _, _ = imu.sample(th, 0.0, 3.0 + a * imu.period_s, 0.0, 0.0, 0.0)
    # world specific force (a, g); body x = (cos, -sin), body z = (sin, cos)
    assert fx == pytest.approx(a * math.cos(th) - G * math.sin(th))
    assert fz == pytest.approx(a * math.sin(th) + G * math.cos(th))
    assert math.hypot(fx, fz) == pytest.approx(math.hypot(a, G))


def test_noise_is_deterministic_per_trial_and_seed_and_has_its_std():
    kw = dict(pitch_noise_rad=0.01, pitch_rate_noise_rad_s=0.2, accel_noise_m_s2=0.5,
              pitch_bias_rad=0.03, pitch_rate_bias_rad_s=-0.1)

    def run(trial=TRIAL, seed=0):
        imu = _imu(trial, seed=seed, **kw)
        return np.array([imu.sample(0.0, 0.0, 0.0, 0.0, 1.0, 2.0) for _ in range(1000)])

    a = run()
    assert np.array_equal(a, run())
    assert not np.array_equal(a, run(seed=1))
    assert not np.array_equal(a, run(Trial(0.02, 9.0, 1.6, 0.5)))
    assert np.mean(a[:, 0]) == pytest.approx(0.03, abs=3 * 0.01 / math.sqrt(1000))
    assert np.mean(a[:, 1]) == pytest.approx(-0.1, abs=3 * 0.2 / math.sqrt(1000))
    for col, std in ((0, 0.01), (1, 0.2), (2, 0.5), (3, 0.5)):
        assert np.std(a[:, col]) == pytest.approx(std, rel=0.1)
    assert np.all(a[:, 4:] == (1.0, 2.0))  # the encoders are exact


@pytest.mark.parametrize(("latency_s", "samples"), [(0.0, 0), (0.0014, 1), (0.0016, 2),
                                                   (0.003, 3)])
def test_latency_is_a_whole_number_of_samples(latency_s, samples):
    imu = _imu(latency_s=latency_s)
    assert imu.latency_samples == samples
    out = [imu.sample(0.001 * k, 0.0, 0.0, 0.0, 0.0, 0.0)[0] for k in range(8)]
    expect = [0.001 * max(k - samples, 0) for k in range(8)]
    assert out == pytest.approx(expect)


def test_a_sample_rate_off_the_tick_grid_is_a_one_line_error():
    from surrogate.errors import InputError

    with pytest.raises(InputError, match=r"imu\.sample_rate_hz must give a period that is a "
                       r"whole number of simulator ticks .*5e-06 s"):
        SimConfig.from_dict({"flight": {"enabled": True}, "imu": {"sample_rate_hz": 3000.0}})
    SimConfig.from_dict({"imu": {"sample_rate_hz": 3000.0}})  # no law: not checked
    with pytest.raises(InputError, match=r"imu\.latency_s must be in \[0, 1\], got -0\.1"):
        SimConfig.from_dict({"imu": {"latency_s": -0.1}})
