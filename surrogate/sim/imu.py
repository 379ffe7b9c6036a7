"""The chassis-mounted IMU at the CoG, and the wheel encoders, as the flight law reads them.

At every sample instant ``t_k = k T`` (``T = 1 / imu.sample_rate_hz``, a whole
number of simulator ticks) the IMU measures, from the true chassis state:

- the pitch θ and the pitch rate θ̇ at ``t_k`` (rad, rad/s; positive nose-down,
  the pitch joint's convention);
- the specific force in the body frame (x forward, z up along the chassis):
  the mean acceleration of the CoG over the sample period,
  ``(v(t_k) - v(t_k - T)) / T``, minus gravity, rotated by the pitch at
  ``t_k`` — what an accelerometer's decimation filter delivers. At rest on
  level ground it reads ``(0, +g)``; in free fall ``(0, 0)``. The first sample
  (no period before it) reads the acceleration as zero;
- the front and the rear axle's wheel speeds relative to the chassis (rad/s),
  from the encoders, without noise.

Pitch, pitch rate and each specific-force axis get white Gaussian noise of
standard deviation ``pitch_noise_rad``, ``pitch_rate_noise_rad_s`` and
``accel_noise_m_s2``; pitch and pitch rate also a constant bias. The noise is
drawn once per trial, for every sample the run can take, from a
``Generator`` seeded by ``imu.seed`` and the trial's factors:
the same trial under the same config reads the same noise.

Latency: a sample is delivered ``L = round(latency_s / T)`` sample periods
after it was taken (Python's round: half to even; 0.4 periods is none, 0.6 is
one). Before ``L`` samples exist the first sample is delivered.
"""

from __future__ import annotations

import math
import struct

import numpy as np

__all__ = ["Imu", "imu_seed"]


def imu_seed(seed: int, trial) -> np.random.SeedSequence:
    """The noise's seed sequence from ``imu.seed`` and the trial's factors (their bits)."""
    tau = trial.tau_nm
    words = [int(seed)]
    for x in (trial.ho_m, trial.vc_m_s, trial.cav_ns_mm, math.nan if tau is None else tau):
        words.append(struct.unpack("<Q", struct.pack("<d", float(x)))[0])
    return np.random.SeedSequence(words)


class Imu:
    """The IMU of one trial: :meth:`sample` at each sample instant.

    Parameters
    ----------
    imu : ImuConfig
    trial : Trial
        Its factors seed the noise.
    max_time_s : float
        Longest run (the noise is drawn for every sample up to it).
    gravity_m_s2 : float
        Gravity's magnitude (acting along -z).

    Attributes
    ----------
    period_s : float
        Sample period T.
    latency_samples : int
        Delay L in whole samples.
    """

    __slots__ = ("period_s", "latency_samples", "g", "k", "noise", "bias", "prev_v", "queue")

    def __init__(self, imu, trial, max_time_s: float, gravity_m_s2: float):
        self.period_s = 1.0 / imu.sample_rate_hz
        self.latency_samples = int(round(imu.latency_s / self.period_s))
        self.g = float(gravity_m_s2)
        self.k = 0
        n = int(math.ceil(max_time_s / self.period_s)) + 2
        std = (imu.pitch_noise_rad, imu.pitch_rate_noise_rad_s, imu.accel_noise_m_s2,
               imu.accel_noise_m_s2)
        if any(s > 0.0 for s in std):
            rng = np.random.default_rng(imu_seed(imu.seed, trial))
            self.noise = (rng.standard_normal((n, 4)) * np.asarray(std)).tolist()
        else:
            self.noise = None
        self.bias = (float(imu.pitch_bias_rad), float(imu.pitch_rate_bias_rad_s))
        self.prev_v = None
        self.queue: list[tuple] = []

    def sample(self, th: float, thd: float, vx: float, vz: float, wf: float,
               wr: float) -> tuple[float, float, float, float, float, float]:
        """Take the sample of this instant from the true state; return the one delivered now.

        Parameters are the chassis pitch (rad) and pitch rate (rad/s), its CoG velocity
        (m/s, world x and z) and the two axles' wheel speeds (rad/s). Returns
        ``(pitch_rad, pitch_rate_rad_s, accel_x_m_s2, accel_z_m_s2, wheel_front_rad_s,
        wheel_rear_rad_s)`` as the flight law takes them.
        """
        if self.prev_v is None:
            ax = az = 0.0
        else:
            ax = (vx - self.prev_v[0]) / self.period_s
            az = (vz - self.prev_v[1]) / self.period_s
        self.prev_v = (vx, vz)
        fz_w = az + self.g
        c, s = math.cos(th), math.sin(th)
        fx, fz = ax * c - fz_w * s, ax * s + fz_w * c
        pitch, rate = th + self.bias[0], thd + self.bias[1]
        if self.noise is not None:
            n = self.noise[min(self.k, len(self.noise) - 1)]
            pitch, rate, fx, fz = pitch + n[0], rate + n[1], fx + n[2], fz + n[3]
        self.k += 1
        out = (pitch, rate, fx, fz, wf, wr)
        lat = self.latency_samples
        if lat == 0:
            return out
        q = self.queue
        q.append(out)
        if len(q) > lat + 1:
            del q[0]
        return q[0]
