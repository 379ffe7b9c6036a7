"""Coverage of the surrogates' intervals at the closed-loop points: counts, bands, Wilson."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from surrogate.crossing_table import CrossingTable
from surrogate.errors import InputError
from surrogate.optimise import OptimiseConfig, demo_fits, optimise_table
from surrogate.optimise.config import GridConfig
from surrogate.verify import VerifyOptions, verify_table, wilson_interval
from surrogate.verify.coverage import (
    coverage_stats,
    interval_coverage,
    predict_intervals,
    verify_interval_kind,
)


def _column(n_in, n_out):
    """``n_in`` outcomes inside [0, 1] (one on each edge), ``n_out`` outside."""
    y = np.concatenate([[0.0, 1.0], np.linspace(0.1, 0.9, n_in - 2),
                        np.where(np.arange(n_out) % 2, -0.5, 1.5)])
    return y, np.zeros(y.size), np.ones(y.size)


@pytest.mark.parametrize(("n_in", "n_out", "in_range"), [
    (18, 2, True), (19, 1, True), (17, 3, False), (20, 0, False), (9, 1, None),
], ids=["90pc", "95pc", "85pc", "100pc", "too-few"])
def test_coverage_counts_the_outcomes_inside_with_its_edges(n_in, n_out, in_range):
    y, lo, hi = _column(n_in, n_out)
    d = coverage_stats(y, lo, hi)
    n = n_in + n_out
    assert d["n"] == n and d["coverage"] == pytest.approx(n_in / n)
    assert d["mean_width"] == pytest.approx(1.0)
    assert (d["coverage_lo"], d["coverage_hi"]) == pytest.approx(wilson_interval(n_in, n))
    assert d["in_range"] is in_range


def test_wilson_bounds_of_the_coverage_match_scipy():
    from scipy.stats import binomtest

    y, lo, hi = _column(37, 3)
    d = coverage_stats(y, lo, hi)
    ci = binomtest(37, 40).proportion_ci(confidence_level=0.95, method="wilson")
    assert (d["coverage_lo"], d["coverage_hi"]) == pytest.approx((ci.low, ci.high), abs=1e-12)


def test_points_without_an_interval_or_an_outcome_are_left_out():
    d = coverage_stats([0.5, math.nan, 0.5, 3.0], [0.0, 0.0, math.nan, 0.0],
                       [1.0, 1.0, 1.0, 1.0])
    assert d["n"] == 2 and d["coverage"] == 0.5
    empty = coverage_stats([], [], [])
    assert empty["n"] == 0 and math.isnan(empty["coverage"]) and empty["in_range"] is None


def test_coverage_per_band_on_a_hand_made_frame():
    # fitted heights 1, 2, 3 cm on a 10 cm wheel: bands 10-20 and 20-30 % wr
    ho = np.array([0.010, 0.015, 0.020, 0.020, 0.025, 0.030, 0.030, 0.030])
    y = np.array([0.5, 2.0, 0.5, 0.5, 0.5, -1.0, 0.5, 0.5])
    landed = np.array([True, True, True, True, True, True, False, True])
    df = pd.DataFrame({"ho_m": ho, "m": y, "landing_pitch_deg": y})
    lo, hi = np.zeros(ho.size), np.full(ho.size, 1.0)
    lo[4], hi[4] = 0.0, 3.0
    intervals = {"m": (lo, hi), "landing_pitch_deg": (lo, hi)}
    compared = {"m": np.ones(ho.size, bool), "landing_pitch_deg": landed}
    cov = interval_coverage(df, intervals, compared, [0.01, 0.02, 0.03], 0.1, "observation")
    assert cov["kind"] == "observation" and cov["level"] == 0.95
    assert list(df.columns[-4:]) == ["m_lo", "m_hi", "landing_pitch_deg_lo",
                                     "landing_pitch_deg_hi"]
    assert cov["metrics"]["m"]["n"] == 8 and cov["metrics"]["m"]["coverage"] == 6 / 8
    assert cov["metrics"]["m"]["mean_width"] == pytest.approx((7 + 3) / 8)
    b1, b2 = cov["by_band"]["10-20 % wr"], cov["by_band"]["20-30 % wr"]
    assert (b1["m"]["n"], b1["m"]["coverage"]) == (4, 3 / 4)  # 1.0, 1.5, 2.0, 2.0 cm
    assert (b2["m"]["n"], b2["m"]["coverage"]) == (4, 3 / 4)  # 2.5, 3.0, 3.0, 3.0 cm
    # the landing pitch on the landings on wheels only
    assert cov["by_band"]["20-30 % wr"]["landing_pitch_deg"]["n"] == 3
    assert cov["metrics"]["landing_pitch_deg"]["coverage"] == 5 / 7


class _Conformal:
    """demo_fits with a conformal interval five times as wide as the observation one."""

    interval_kinds = ("observation", "conformal")

    def __init__(self, fits):
        self._fits = fits

    def __getattr__(self, name):
        return getattr(self._fits, name)

    def predict_interval(self, metric, ho_m, X, level=0.95, kind="observation"):
        lo, hi = self._fits.predict_interval(metric, ho_m, X, level=level)
        if kind != "conformal":
            return lo, hi
        mid, half = (lo + hi) / 2, (hi - lo) / 2
        return mid - 5 * half, mid + 5 * half


CFG = OptimiseConfig(grid=GridConfig(vc_m_s=(3.0, 6.0, 9.0, 12.0, 15.0),
                                     ho_pct_wr=(25.0, 50.0, 75.0, 100.0)))


def test_the_kind_checked_is_the_tables_else_auto():
    fits, conf = demo_fits(), _Conformal(demo_fits())
    table = optimise_table(fits, CFG)
    assert table.meta["interval_kind"] == "observation"
    assert verify_interval_kind(fits, table) == "observation"
    assert verify_interval_kind(conf, table) == "observation"  # what the table used
    bare = CrossingTable(table.frame, table.vc_m_s, table.ho_m, {
        k: v for k, v in table.meta.items() if k != "interval_kind"})
    assert verify_interval_kind(conf, bare) == "conformal"
    conformal = CrossingTable(table.frame, table.vc_m_s, table.ho_m,
                              dict(table.meta, interval_kind="conformal"))
    with pytest.raises(InputError, match="interval_kind"):
        verify_interval_kind(fits, conformal)


def test_the_intervals_are_the_fits_at_each_point():
    conf = _Conformal(demo_fits())
    vc, ho, cav = np.array([4.0, 10.0]), np.array([0.03, 0.05]), np.array([1.0, 3.0])
    tau = np.full(2, math.nan)
    obs = predict_intervals(conf, vc, ho, cav, tau, ["dxw_max_m"], "observation")
    wide = predict_intervals(conf, vc, ho, cav, tau, ["dxw_max_m"], "conformal")
    for k in range(2):
        want = demo_fits().predict_interval("dxw_max_m", ho[k], [[vc[k], cav[k]]])
        assert obs["dxw_max_m"][0][k] == pytest.approx(want[0][0])
        assert obs["dxw_max_m"][1][k] == pytest.approx(want[1][0])
    w_obs = obs["dxw_max_m"][1] - obs["dxw_max_m"][0]
    assert wide["dxw_max_m"][1] - wide["dxw_max_m"][0] == pytest.approx(5 * w_obs)


def test_the_closed_loop_summary_holds_the_coverage():
    from test_verify_closed_loop import _tuned, fake_simulate

    table = optimise_table(demo_fits(), CFG)
    rep = verify_table(_tuned(table), VerifyOptions(points=30, seed=4), fits=demo_fits(),
                       simulate=fake_simulate)
    cov = rep.summary["interval_coverage"]
    assert cov["kind"] == "observation" and cov["level"] == 0.95
    assert set(cov["metrics"]) == set(rep.summary["prediction_error"])
    assert set(cov["by_band"]) == set(rep.summary["prediction_error_by_band"])
    pts = rep.points
    for m, d in cov["metrics"].items():
        assert d["n"] == rep.summary["prediction_error"][m]["n"]
        inside = (pts[m] >= pts[f"{m}_lo"]) & (pts[m] <= pts[f"{m}_hi"])
        assert d["coverage"] == pytest.approx(inside[pts["status"] == "ok"].mean())
    assert sum(b["dxw_max_m"]["n"] for b in cov["by_band"].values()) == \
        cov["metrics"]["dxw_max_m"]["n"]
    assert "coverage of the 95% observation intervals" in rep.text()
