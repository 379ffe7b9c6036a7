"""Force laws alone against the formulas of simulator-facts (SI units)."""

import math

import pytest

from surrogate.sim.config import ContactConfig
from surrogate.sim.contact import (
    ContactLaw,
    adams_step,
    adams_step_slope,
    friction_coefficient,
    friction_slope,
    impact_force,
)

LAW = ContactLaw.from_config(ContactConfig())


def test_si_conversion_of_table_1():
    assert LAW.k == pytest.approx(1000 * 1000**1.1, rel=1e-12)
    assert LAW.k == pytest.approx(1.995e6, rel=1e-3)
    assert LAW.cmax == pytest.approx(1.0e4)
    assert LAW.d == pytest.approx(1.0e-5)
    assert (LAW.vs, LAW.vd) == pytest.approx((1.5, 4.0))
    assert (LAW.mu_s, LAW.mu_d, LAW.e) == (1.0, 0.95, 1.1)


@pytest.mark.parametrize("x", [-1.0, 0.0, 0.1, 0.37, 0.5, 0.9, 1.0, 2.0])
def test_step_matches_cubic_formula(x):
    x0, h0, x1, h1 = 0.0, 2.0, 1.0, -3.0
    if x <= x0:
        expected = h0
    elif x >= x1:
        expected = h1
    else:
        d = (x - x0) / (x1 - x0)
        expected = h0 + (h1 - h0) * d**2 * (3 - 2 * d)
    assert adams_step(x, x0, h0, x1, h1) == pytest.approx(expected, abs=1e-15)


def test_step_is_c1():
    eps = 1e-7
    for x in (1e-9, 0.25, 0.5, 0.999999):
        num = (adams_step(x + eps, 0, 0, 1, 1) - adams_step(x - eps, 0, 0, 1, 1)) / (2 * eps)
        assert adams_step_slope(x, 0, 0, 1, 1) == pytest.approx(num, abs=1e-6)
    assert adams_step_slope(0.0, 0, 0, 1, 1) == 0.0 and adams_step_slope(1.0, 0, 0, 1, 1) == 0.0


@pytest.mark.parametrize("pen_m, rate", [(1e-6, 0.0), (5e-6, 0.3), (2e-5, -1.0), (1e-3, 2.0)])
def test_impact_force_equals_equation_1(pen_m, rate):
    r = 0.0745
    x = r - pen_m
    k, e, cmax, d = 1000 * 1000**1.1, 1.1, 1e4, 1e-5
    damping = cmax if pen_m >= d else adams_step(x, r - d, cmax, r, 0.0)
    expected = max(0.0, k * pen_m**e - damping * rate)
    assert impact_force(x, rate, r, k, e, cmax, d) == pytest.approx(expected, rel=1e-12)


def test_impact_force_zero_outside_and_never_pulls():
    assert impact_force(0.08, -5.0, 0.0745, LAW.k, 1.1, 1e4, 1e-5) == 0.0
    # separating fast at small penetration: damping would pull, the max() clips it
    assert LAW.normal(0.0745 - 2e-5, 10.0, 0.0745) == 0.0


def test_damping_ramps_from_zero_at_touch_to_cmax_at_d():
    r = 0.0745
    assert LAW.damping(r, r) == 0.0
    assert LAW.damping(r - 0.5e-5, r) == pytest.approx(0.5e4)
    assert LAW.damping(r - 1e-5, r) == pytest.approx(1e4)
    assert LAW.damping(r - 1e-3, r) == pytest.approx(1e4)


@pytest.mark.parametrize("v", [-6.0, -4.0, -2.5, -1.5, -0.1, 0.0, 0.1, 1.0, 1.5, 3.0, 4.0, 9.0])
def test_friction_law_piecewise(v):
    mu_s, mu_d, vs, vd = 1.0, 0.95, 1.5, 4.0
    if abs(v) <= vs:
        expected = adams_step(v, -vs, mu_s, vs, -mu_s)
    elif abs(v) < vd:
        expected = -adams_step(abs(v), vs, mu_s, vd, mu_d) * math.copysign(1, v)
    else:
        expected = -mu_d * math.copysign(1, v)
    assert friction_coefficient(v, mu_s, mu_d, vs, vd) == pytest.approx(expected, abs=1e-15)
    assert LAW.mu(v) == pytest.approx(expected, abs=1e-15)


def test_friction_regularised_values():
    assert LAW.mu(0.0) == 0.0  # no true sticking
    assert LAW.mu(0.1) == pytest.approx(-0.0993, abs=1e-3)  # ~0.1 at 0.1 m/s slip
    assert LAW.mu(1.5) == -1.0 and LAW.mu(10.0) == -0.95
    # continuity at the transition velocities and odd symmetry
    for v in (1.5, 4.0):
        assert LAW.mu(v - 1e-9) == pytest.approx(LAW.mu(v + 1e-9), abs=1e-6)
        assert LAW.mu(-v) == -LAW.mu(v)
    eps = 1e-7
    for v in (-3.0, -0.7, 0.2, 2.2):
        num = (LAW.mu(v + eps) - LAW.mu(v - eps)) / (2 * eps)
        assert friction_slope(v, 1.0, 0.95, 1.5, 4.0) == pytest.approx(num, abs=1e-5)


def test_static_penetration_inverts_the_spring_term():
    w = 10.0
    pen = LAW.static_penetration_m(w)
    assert LAW.k * pen**LAW.e == pytest.approx(w, rel=1e-12)


def _random_contacts(n, seed=0):
    """Contacts of the implicit solve: a penetration, start-of-step normal and slip
    velocities, and a symmetric positive-definite 2 x 2 block of dt W."""
    import numpy as np

    rng = np.random.default_rng(seed)
    r = 0.0745
    for _ in range(n):
        pen = 10 ** rng.uniform(-7, -3.5)
        bn, bt = rng.normal(0, 3.0), rng.normal(0, 5.0)
        L = rng.normal(0, 1.0, (2, 2)) * 10 ** rng.uniform(-5, -2)
        A = L @ L.T + np.eye(2) * 1e-7
        yield r - pen, r, bn, bt, A[0, 0], A[0, 1], A[1, 0], A[1, 1]


def test_compiled_contact_solve_satisfies_equation_1_and_the_friction_law():
    """The compiled scalar solve returns forces that, at the end-of-step velocities
    they produce, equal equation 1's normal force and the Adams friction force
    written in this module."""
    from surrogate.sim._kernel import solve_contact

    checked = 0
    for dist, r, bn, bt, ann, ant, atn, att in _random_contacts(400):
        fn, ft = solve_contact(LAW.params, dist, r, bn, bt, ann, ant, atn, att)
        vn = bn + ann * fn + ant * ft
        vt = bt + atn * fn + att * ft
        fn_law = impact_force(dist, vn, r, LAW.k, LAW.e, LAW.cmax, LAW.d)
        assert fn >= 0.0
        assert fn == pytest.approx(fn_law, rel=1e-8, abs=1e-6)
        if fn > 1e-6:
            mu = friction_coefficient(vt, LAW.mu_s, LAW.mu_d, LAW.vs, LAW.vd)
            assert ft / fn == pytest.approx(mu, abs=1e-9)
            checked += 1
    assert checked > 100
