"""Take-off as the flight law sees it: the Python law (its defaults) on the ideal 1 kHz IMU
over DoE-like crossings (hO in {0.25, 0.5, 0.9} wr, vc in {9, 12, 15} m/s, c_AV 1.6).

Measured (the law's defaults, takeoff_accel_m_s2 = 3, debounce_s = 5 ms), delay from the
true take-off (the first sample of the flight the metrics use) to the first detection at
or after it: 44.7, 53.4, 55.5 ms (0.25 wr), 46.2, 57.5, 67.4 ms (0.5 wr), 68.6, 812, 1004 ms
(0.9 wr). The chassis' specific force does not drop to free fall at take-off: the
suspension, compressed by the last collision, extends and rings for 40-60 ms, and the
accelerometer at the chassis' CoG reads its force. A vehicle that tumbles reads more: the
chassis' CoG circles the system's CoM at the pitch rate ω, a steady ω² d (d ~ 2 cm, 4-6
m/s² at 14-18 rad/s) above the 3 m/s² threshold, so at 0.9 wr and 12-15 m/s the law sees
take-off only near the landing. On 3 of the 9 trials it also fires between t1 and the
take-off, during the climb, while the front suspension's rebound leaves the chassis near
free fall (the rear collision's force then ends that false flight).
"""

import math

import numpy as np
import pytest

from surrogate.sim import SimConfig, simulate

WR = 0.0745
CFG = SimConfig.from_dict({"flight": {"enabled": True}})
LAW = CFG.flight
REBOUND_MARGIN_S = 0.070
"""The suspension's rebound after take-off, measured: the longest time from the take-off
until the specific force stays below the threshold, 62.6 ms here, rounded up."""
DELAY_BOUND_S = LAW.debounce_s + 1.0 / CFG.imu.sample_rate_hz + REBOUND_MARGIN_S
TUMBLING = {(0.9, 12.0), (0.9, 15.0)}
CASES = [(h, v) for h in (0.25, 0.5, 0.9) for v in (9.0, 12.0, 15.0)]


def _case(h, v):
    marks = [pytest.mark.xfail(strict=True, reason="a tumbling chassis reads its circling of "
                               "the system's CoM, above the take-off threshold")] \
        if (h, v) in TUMBLING else []
    return pytest.param(h, v, marks=marks, id=f"{h}wr-{v:g}")


@pytest.fixture(scope="module")
def runs():
    return {}


def _run(runs, h, v):
    if (h, v) not in runs:
        runs[h, v] = simulate(h * WR, v, 1.6, config=CFG)
    return runs[h, v]


def _rises(traj):
    on = traj["flight_active"] > 0.5
    return traj["t"][on & ~np.r_[False, on[:-1]]]


@pytest.mark.parametrize(("h", "v"), [pytest.param(h, v, id=f"{h}wr-{v:g}") for h, v in CASES])
def test_the_law_never_fires_before_t1(runs, h, v):
    res = _run(runs, h, v)
    rises = _rises(res.trajectory)
    assert rises.size and math.isfinite(res.row["t1_s"])
    assert rises[0] >= res.row["t1_s"]


@pytest.mark.parametrize(("h", "v"), [_case(h, v) for h, v in CASES])
def test_take_off_is_detected_within_the_stated_delay(runs, h, v):
    res = _run(runs, h, v)
    row = res.row
    take_off = row["landing_s"] - row["airborne_s"]
    assert row["airborne_s"] > 0.1
    after = _rises(res.trajectory)
    after = after[after >= take_off]
    assert after.size
    assert after[0] - take_off <= DELAY_BOUND_S
