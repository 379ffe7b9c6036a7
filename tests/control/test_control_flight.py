"""The flight law's state machine, its saturation to the motor line and its parameters."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from surrogate.control.flight import FlightConstants, FlightLaw, FlightLawParams, f32
from surrogate.control.flight_meta import flight_law_of, flight_meta
from surrogate.control.motor import MotorLine
from surrogate.errors import InputError

LINE = MotorLine(6.0, 242.0, 1.2)
G = 9.81


def _law(**kw):
    return FlightLaw(FlightLawParams(**kw), LINE)


def _fly(law, n, pitch=0.1, rate=0.0, w=100.0, az=0.0):
    return [law.step(pitch, rate, 0.0, az, w, w) for _ in range(n)]


def test_takeoff_after_the_debounce_and_touchdown_on_the_spike():
    law = _law(debounce_s=0.005)
    assert _fly(law, 3, az=G) == [(False, 0.0)] * 3
    out = _fly(law, 6)
    assert [on for on, _ in out] == [False] * 4 + [True] * 2  # the 5th low reading
    assert law.ground_speed_rad_s == 100.0
    assert out[-1][1] == f32(f32(5.0 * f32(0.1)))
    assert law.step(0.1, 0.0, 0.0, 16.0, 100.0, 100.0) == (False, 0.0)  # above 15 m/s^2
    # a reading between the thresholds neither lands nor takes off
    law.reset()
    _fly(law, 5)
    assert law.airborne
    assert law.step(0.1, 0.0, 3.0, 14.0, 100.0, 100.0)[0]


def test_an_interrupted_window_starts_again():
    law = _law(debounce_s=0.003)
    _fly(law, 2)
    law.step(0.0, 0.0, 0.0, G, 50.0, 50.0)  # back on the ground
    assert [on for on, _ in _fly(law, 3, w=80.0)] == [False, False, True]
    assert law.ground_speed_rad_s == 80.0


def test_recovery_brings_the_wheels_back_to_ground_speed():
    law = _law(debounce_s=0.001, recover_after_s=0.003, kw_nm_s_rad=0.05)
    law.step(0.0, 0.0, 0.0, 0.0, 100.0, 100.0)  # take-off at 100 rad/s: air period 1
    law.step(0.0, 0.0, 0.0, 0.0, 100.0, 100.0)  # 2: attitude
    on, tau = law.step(0.0, 0.0, 0.0, 0.0, 120.0, 110.0)  # 3: recovery
    assert on and tau == f32(-f32(0.05) * 15.0)


def test_max_air_lets_go_and_does_not_re_engage_in_the_same_flight():
    law = _law(debounce_s=0.001, max_air_s=0.004)
    assert [on for on, _ in _fly(law, 8)] == [True] * 4 + [False] * 4
    law.step(0.0, 0.0, 0.0, G, 100.0, 100.0)  # a ground reading re-arms
    assert _fly(law, 1)[0][0]


def test_non_finite_readings():
    nan, inf = math.nan, math.inf
    law = _law(debounce_s=0.001)
    assert law.step(0.1, 0.0, nan, 0.0, 100.0, 100.0) == (False, 0.0)  # detection unchanged
    assert law.step(0.1, 0.0, 0.0, 0.0, nan, 100.0) == (True, 0.0)  # line unknown
    assert law.ground_speed_rad_s == 0.0  # the candidate was not finite: the last finite one
    assert law.step(nan, 0.0, inf, 0.0, 100.0, 100.0) == (True, 0.0)  # coast, still flying
    # coast is saturated to the line: beyond the no-load speed only braking remains
    assert law.step(0.0, inf, 0.0, 0.0, 1000.0, 1000.0) == (True, f32(-1.2))
    # a finite command beyond single precision saturates
    assert law.step(1e38, 1e38, 0.0, 0.0, 0.0, 0.0) == (True, f32(1.2))
    # a finite specific force that overflows single precision is a touchdown
    assert law.step(0.0, 0.0, 1e30, 0.0, 0.0, 0.0) == (False, 0.0)


def test_no_common_torque_gives_zero():
    law = _law(debounce_s=0.001)
    assert law.step(0.0, 0.0, 0.0, 0.0, 1000.0, -1000.0) == (True, 0.0)


finite = st.floats(-1e39, 1e39, allow_nan=False, width=64)
reading = st.one_of(finite, st.sampled_from([math.nan, math.inf, -math.inf, 0.0, -0.0]),
                    st.floats(-400.0, 400.0))


@settings(max_examples=300, deadline=None)
@given(st.lists(st.tuples(*[reading] * 6), min_size=1, max_size=40),
       st.floats(0.1, 30.0), st.floats(50.0, 400.0), st.floats(0.1, 3.0),
       st.one_of(st.none(), st.floats(0.1, 3.0)))
def test_the_torque_is_always_within_the_motor_line(steps, tau0, w0, lim, brake):
    line = MotorLine(tau0, w0, lim, brake)
    law = FlightLaw(FlightLawParams(debounce_s=0.001, recover_after_s=0.01), line)
    c = law.constants
    for s in [(0.0, 0.0, 0.0, 0.0, 10.0, 10.0), *steps]:
        on, tau = law.step(*s)
        assert math.isfinite(tau)
        if not on:
            assert tau == 0.0
            continue
        wf, wr = f32(s[4]), f32(s[5])
        if not (math.isfinite(wf) and math.isfinite(wr)):
            assert tau == 0.0
            continue
        (lf, hf), (lr, hr) = c.bounds(wf), c.bounds(wr)
        lo, hi = max(lf, lr), min(hf, hr)
        if hi < lo:
            assert tau == 0.0
            continue
        assert lo <= tau <= hi
        # and within the double-precision line at the measured speeds, to float32 rounding
        for w in (wf, wr):
            dlo, dhi = line.bounds(w)
            tol = 4e-7 * max(1.0, abs(line.tau0 * w * line.inv_w0))
            assert dlo - tol <= tau <= dhi + tol, (w, tau, dlo, dhi)


def test_constants_are_float32_and_the_counts_exact():
    c = FlightConstants.of(FlightLawParams(), LINE)
    assert (c.debounce_periods, c.recover_periods, c.max_air_periods) == (5, 250, 2000)
    for v in (c.kp, c.kd, c.slope, c.takeoff2, c.neg_brake):
        assert float(np.float32(v)) == v
    assert FlightConstants.of(FlightLawParams(debounce_s=0.0), LINE).debounce_periods == 1


@pytest.mark.parametrize("kw, match", [
    ({"control_period_s": 0.0}, "control_period_s must be positive"),
    ({"kp_nm_rad": -1.0}, "kp_nm_rad must be in"),
    ({"debounce_s": math.nan}, "debounce_s must be finite"),
    ({"takeoff_accel_m_s2": 20.0}, "takeoff_accel_m_s2 must be below"),
    ({"max_air_s": 1e7}, "2\\*\\*31 control periods"),
], ids=["period", "negative-gain", "nan", "thresholds", "too-long"])
def test_parameters_are_checked(kw, match):
    with pytest.raises(InputError, match=match):
        FlightLawParams(**kw)


def test_meta_round_trip_and_errors():
    from types import SimpleNamespace

    p = FlightLawParams(kp_nm_rad=7.0)
    t = SimpleNamespace(meta={"flight": flight_meta(p, 6.0, 242.0, 1.2, 2.0)})
    law = flight_law_of(t)
    assert law.params == p and law.motor.brake == 2.0
    assert flight_law_of(SimpleNamespace(meta={})) is None
    t.meta["flight"]["params"]["kq"] = 1.0
    with pytest.raises(InputError, match="'kq' is not one of"):
        flight_law_of(t)
    with pytest.raises(InputError, match="no_load_speed_rad_s must be positive"):
        flight_meta(p, 6.0, 0.0, 1.2)
    with pytest.raises(InputError, match="flight must be an object"):
        flight_law_of(SimpleNamespace(meta={"flight": [1]}))
