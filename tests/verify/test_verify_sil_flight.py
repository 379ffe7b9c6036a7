"""The compiled flight law through ctypes (CFlightLaw) equals its Python twin bit for bit."""

from __future__ import annotations

import math
import struct

import numpy as np
import pytest

from surrogate.control.flight import FlightLawParams
from surrogate.control.flight_meta import flight_law_of, flight_meta
from surrogate.errors import InputError
from surrogate.optimise import OptimiseConfig, demo_fits, optimise_table
from surrogate.optimise.config import GridConfig
from surrogate.verify import CFlightLaw, find_compiler, load_flight_law

CFG = OptimiseConfig(grid=GridConfig(vc_m_s=(3.0, 9.0, 15.0), ho_pct_wr=(25.0, 100.0)))
pytestmark = pytest.mark.skipif(find_compiler() is None, reason="no C compiler")


@pytest.fixture(scope="module")
def table():
    t = optimise_table(demo_fits(), CFG)
    t.meta["flight"] = flight_meta(FlightLawParams(debounce_s=0.003, recover_after_s=0.02,
                                                   max_air_s=0.08), 6.0, 242.0, 1.2, 2.0)
    return t


@pytest.fixture()
def cache(tmp_path):
    d = tmp_path / "cache"
    d.mkdir(mode=0o700)
    return d


def _bits(x: float) -> bytes:
    return struct.pack("<f", x)


def test_c_through_ctypes_equals_the_twin(table, cache):
    c, py = load_flight_law(table, cache_dir=cache), flight_law_of(table)
    assert isinstance(c, CFlightLaw)
    rng = np.random.default_rng(3)
    specials = [math.nan, math.inf, -math.inf, 1e30, -1e300, 0.0, -0.0, 3.0, 15.0]
    flights = 0
    for k in range(10_000):
        if k % 2500 == 0:
            c.reset()
            py.reset()
        free = (k // 60) % 2 == 0  # alternate a minute of flight with one on the ground
        x = rng.normal(0.0, 1.0, 6) * [0.5, 5.0, 1.0, 1.0, 150.0, 150.0]
        x[3] += 0.0 if free else 9.81 * rng.choice([1.0, 3.0])
        for i in np.flatnonzero(rng.random(6) < 0.02):
            x[i] = rng.choice(specials)
        a, b = c.step(*x.tolist()), py.step(*x.tolist())
        assert a[0] == b[0] and _bits(a[1]) == _bits(b[1]), (k, x, a, b)
        assert c.airborne == py.airborne
        flights += a[0]
    assert 1000 < flights < 9000
    # the state the C keeps is the twin's
    assert c.state.air_periods == py.air_periods and c.state.low_periods == py.low_periods
    assert _bits(c.state.ground_speed_rad_s) == _bits(py.ground_speed_rad_s)


def test_reset_returns_to_the_ground(table, cache):
    c = load_flight_law(table, cache_dir=cache)
    for _ in range(5):
        c.step(0.1, 0.0, 0.0, 0.0, 50.0, 50.0)
    assert c.airborne
    c.reset()
    assert not c.airborne and c.state.armed == 1 and c.state.air_periods == 0


def test_a_table_without_a_law_is_refused(cache):
    with pytest.raises(InputError, match="no flight law"):
        load_flight_law(optimise_table(demo_fits(), CFG), cache_dir=cache)


def test_a_library_without_the_law_is_refused(cache):
    from surrogate.verify import build_library

    lib, _ = build_library(optimise_table(demo_fits(), CFG), cache_dir=cache)
    with pytest.raises(InputError, match="has no flight law"):
        CFlightLaw(lib)
