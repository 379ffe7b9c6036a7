"""Pitch against time simulated again in this process: table and baseline arms, events."""

from __future__ import annotations

import inspect
import math

import numpy as np
import pytest

from surrogate.control import TableController
from surrogate.control.flight import FlightLawParams
from surrogate.control.flight_meta import flight_meta
from surrogate.crossing_table import CrossingTable
from surrogate.optimise import OptimiseConfig, demo_fits, optimise_table
from surrogate.optimise.config import GridConfig
from surrogate.sim.config import SimConfig
from surrogate.verify.plots import pitch_time_figure
from surrogate.verify.traces import pitch_traces

CFG = OptimiseConfig(grid=GridConfig(vc_m_s=(3.0, 9.0, 15.0), ho_pct_wr=(25.0, 100.0)))
TAKES_A_LAW = "flight_law" in inspect.signature(TableController).parameters


def _check(traces):
    assert len(traces) == 1 and set(traces[0]["arms"]) == {"table", "baseline"}
    for d in traces[0]["arms"].values():
        assert d["status"] == "ok"
        assert d["t_s"].shape == d["pitch_deg"].shape and d["t_s"].size > 100
        assert d["takeoff_s"] < d["landing_s"]  # 12 m/s: the vehicle flies
        i = int(np.searchsorted(d["t_s"], d["landing_s"]))
        want = (d["pitch_deg"][i] + 180.0) % 360.0 - 180.0
        assert want == pytest.approx(d["landing_pitch_deg"], abs=1e-6) or math.isnan(want)
    assert pitch_time_figure(traces).axes


def test_pitch_traces_of_a_table_without_a_law():
    table = optimise_table(demo_fits(), CFG)
    _check(pitch_traces(table, SimConfig(), [(12.0, 0.03)], 1.0, 0.01, 6.4))


@pytest.mark.skipif(not TAKES_A_LAW, reason="the controller takes no flight law")
def test_pitch_traces_with_the_law():
    base = optimise_table(demo_fits(), CFG)
    table = CrossingTable(base.frame, base.vc_m_s, base.ho_m, {
        **base.meta, "flight": flight_meta(FlightLawParams(), 6.0, 242.0, 1.2)})
    _check(pitch_traces(table, SimConfig(), [(12.0, 0.03)], 1.0, 0.01, 6.4))
