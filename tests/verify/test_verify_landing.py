"""The landing verdict: three arms, per-arm statistics with intervals, the checks, the sweep."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

from surrogate.control.flight import FlightLawParams
from surrogate.control.flight_meta import flight_meta
from surrogate.crossing_table import CrossingTable
from surrogate.optimise import OptimiseConfig, demo_fits, optimise_table
from surrogate.optimise.config import GridConfig
from surrogate.sim.config import SimConfig
from surrogate.verify import VerifyOptions, verify_table, wilson_interval
from surrogate.verify.intervals import bootstrap_median_interval
from surrogate.verify.landing import (
    fallback_fraction,
    landing_checks,
    landing_summary,
    tipover_map,
)
from surrogate.verify.landing_sweep import NO_IMU, landing_levels

CFG = OptimiseConfig(grid=GridConfig(vc_m_s=(3.0, 6.0, 9.0, 12.0, 15.0),
                                     ho_pct_wr=(25.0, 50.0, 75.0, 100.0)))


@dataclass(frozen=True)
class _Imu:
    latency_s: float = 0.0
    pitch_rate_noise_rad_s: float = 0.0


@dataclass(frozen=True)
class _Drive:
    no_load_speed_rad_s: float = 240.0
    rotor_inertia_kg_m2: float = 3e-6


@dataclass(frozen=True)
class _Cfg:
    drive: object = field(default_factory=_Drive)
    imu: object = field(default_factory=_Imu)


@pytest.fixture(scope="module")
def plain():
    return optimise_table(demo_fits(), CFG)


@pytest.fixture(scope="module")
def with_law(plain):
    meta = dict(plain.meta)
    meta["flight"] = flight_meta(FlightLawParams(), 6.0, 242.0, 1.2)
    return CrossingTable(plain.frame.copy(), plain.vc_m_s, plain.ho_m, meta)


def flying(trial, config):
    """Stand-in: above 8 m/s the vehicle flies; without the law it tips over above 10 m/s,
    with it above 14 m/s; the law lands flatter; deterministic."""
    v, law = trial["vc_m_s"], bool(trial.get("flight"))
    flies = v > 8.0
    tip = v > (14.0 if law else 10.0)
    nl = config.drive.no_load_speed_rad_s
    tip = tip or (law and nl < 200.0 and v > 9.0)  # a slower drive: the law saves less
    lands = not tip
    return {"status": "ok", "crossed": not tip, "dxw_exceeds_limit": False, "tipped_over": tip,
            "lands_on_wheels": lands,
            "landing_pitch_deg": (2.0 if law else 15.0) if lands else math.nan,
            "airborne_s": 0.1 if flies else 0.0, "delta_ec_j": v, "pitch_rate_t2_rad_s": 0.3 * v,
            "cdwo_s": 0.02, "dxw_max_m": 0.01,
            "touchdown_accel_peak_m_s2": 30.0 if lands else math.nan,
            "flight_active_s": 0.08 if (flies and law) else 0.0,
            "pitch_rate_flight_rad_s": -1.0 if flies else math.nan}


def test_three_arms_on_the_same_points(with_law):
    opts = VerifyOptions(points=60, seed=2)
    rep = verify_table(with_law, opts, simulate=flying)
    df = rep.points
    for col in ("tipped_over", "tipped_over_baseline", "tipped_over_law", "status_law",
                "landing_pitch_deg_law", "touchdown_accel_peak_m_s2_baseline",
                "lands_on_wheels_law", "flight_active_s", "pitch_rate_flight_rad_s_law"):
        assert col in df, col
    vc = df["vc_m_s"].to_numpy()
    assert np.array_equal(df["tipped_over"].to_numpy(bool), vc > 14.0)
    assert np.array_equal(df["tipped_over_baseline"].to_numpy(bool), vc > 10.0)
    assert np.array_equal(df["tipped_over_law"].to_numpy(bool), vc > 14.0)
    land = rep.summary["landing"]
    assert set(land["arms"]) == {"table", "baseline", "law"}
    t, b = land["arms"]["table"], land["arms"]["baseline"]
    k = int((vc > 14.0).sum())
    assert t["tipped_over"]["fraction"] == pytest.approx(k / 60)
    assert (t["tipped_over"]["lo"], t["tipped_over"]["hi"]) == pytest.approx(wilson_interval(k, 60))
    assert t["abs_landing_pitch_median_deg"]["value"] == 2.0
    assert b["abs_landing_pitch_median_deg"]["value"] == 15.0
    assert t["touchdown_accel_peak_median_g"]["value"] == pytest.approx(30.0 / 9.80665)
    assert t["flight_mean_s"]["value"] == pytest.approx(0.1)
    assert rep.summary["rates"]["tipped_over"]["law"]["fraction"] == pytest.approx(k / 60)
    checks = {c["check"]: c["pass"] for c in land["checks"]}
    assert checks["median |landing pitch| over the landings on wheels"]
    assert land["pass"] == all(checks.values())
    text = rep.text()
    assert "landing verdict" in text and "law " in text and "[pass]" in text
    assert land["flight_law"].startswith("Python")


def test_without_the_law_arm_two_arms(with_law):
    rep = verify_table(with_law, VerifyOptions(points=10, seed=2, law_arm=False),
                       simulate=flying)
    assert "tipped_over_law" not in rep.points
    assert set(rep.summary["landing"]["arms"]) == {"table", "baseline"}


def test_a_table_without_a_law_keeps_its_two_arms(plain, with_law):
    rep = verify_table(plain, VerifyOptions(points=10, seed=2), simulate=flying)
    assert "landing" not in rep.summary
    assert not [c for c in rep.points if c.endswith("_law")]
    assert "lands_on_wheels_baseline" not in rep.points
    assert "law" not in rep.summary["rates"]["tipped_over"]
    assert rep.landing_pass is None


def test_landing_sweep_changes_the_drive(with_law):
    opts = VerifyOptions(points=40, seed=2, landing_sweep_points=30,
                         landing_sweep_no_load_factors=(0.7, 1.2),
                         landing_sweep_rotor_inertia_factors=(0.0,))
    rep = verify_table(with_law, opts, simulate=flying)
    rows = rep.summary["landing"]["sweep"]
    kinds = [r["kind"] for r in rows]
    assert kinds[:4] == ["nominal", "no_load_speed", "no_load_speed", "rotor_inertia"]
    assert set(kinds[4:]) <= {"pitch_rate_noise", "latency"}
    vc = rep.points["vc_m_s"].to_numpy()[:30]
    assert all(r["n"] == 30 for r in rows)
    assert rows[0]["tipped_over"]["fraction"] == pytest.approx((vc > 14.0).mean())
    assert rows[1]["tipped_over"]["fraction"] == pytest.approx((vc > 9.0).mean())  # 0.7 x 243
    assert rows[2]["tipped_over"]["fraction"] == rows[0]["tipped_over"]["fraction"]
    lo, hi = rows[1]["tipped_over"]["lo"], rows[1]["tipped_over"]["hi"]
    assert lo <= rows[1]["tipped_over"]["fraction"] <= hi
    if getattr(SimConfig(), "imu", None) is None:
        assert NO_IMU in rep.notes
    assert "landing sweep" in rep.text()


def test_landing_levels_change_the_imu_when_there_is_one():
    cfg = _Cfg()
    levels, notes = landing_levels(VerifyOptions(), cfg)
    assert not notes
    kinds = [lv.kind for lv in levels]
    assert kinds == ["no_load_speed"] * 2 + ["rotor_inertia"] * 2 + ["pitch_rate_noise"] * 2 + [
        "latency"] * 2
    assert [lv.config.imu.latency_s for lv in levels[-2:]] == [0.002, 0.005]
    assert levels[0].config.drive.no_load_speed_rad_s == pytest.approx(192.0)
    assert levels[4].config.imu.pitch_rate_noise_rad_s == 0.05


def _frame(tip_t, tip_b, pitch_t, n=100):
    """A synthetic three-arm frame: ``tip_*`` tip-overs out of ``n``, the table's landings
    on wheels at ``pitch_t`` deg."""
    rng = np.random.default_rng(0)
    df = pd.DataFrame({"vc_m_s": rng.uniform(2, 15, n), "ho_m": rng.uniform(0.01, 0.07, n)})
    for suffix, k, pitch in (("", tip_t, pitch_t), ("_baseline", tip_b, 20.0)):
        tip = np.arange(n) < k
        df[f"status{suffix}"] = "ok"
        df[f"tipped_over{suffix}"] = tip
        df[f"crossed{suffix}"] = ~tip
        df[f"dxw_exceeds_limit{suffix}"] = False
        df[f"lands_on_wheels{suffix}"] = ~tip
        df[f"landing_pitch_deg{suffix}"] = np.where(tip, 170.0, pitch)
        df[f"airborne_s{suffix}"] = 0.05
    return df


def _table(n_cells=20, n_fallback=4):
    frame = pd.DataFrame({"feasible": np.arange(n_cells) >= n_fallback,
                          "score": np.where(np.arange(n_cells) >= n_fallback, 0.5, -1.0)})
    return SimpleNamespace(frame=frame)


@pytest.mark.parametrize(("tip_t", "tip_b", "passes"), [
    (10, 40, True),   # 10 % [5.5, 17.4] against 40 %
    (20, 40, True),   # exactly half, upper bound 28.9 % < 40 %
    (21, 40, False),  # more than half
    (10, 19, False),  # more than half of 19 %
    (5, 12, True),    # 5 % <= 6 %, upper bound 11.2 % < 12 %
    (5, 11, False),   # 5 % <= 5.5 %, but the upper bound 11.2 % is above 11 %
], ids=["well-below", "half", "above-half", "above-half-small", "bound-below", "bound-above"])
def test_tipover_check(tip_t, tip_b, passes):
    df = _frame(tip_t, tip_b, 3.0)
    land = landing_summary(df, _table(), seed=0, arms=("table", "baseline"))
    nw = {"fraction": 0.95, "lo": 0.9, "hi": 0.98, "n": 100}
    assert landing_checks(land, nw)[0]["pass"] == passes


def test_tipover_check_needs_the_upper_bound_below_the_baseline():
    # 2 of 20 is half of 4 of 20, but its upper bound (30.1 %) is above 20 %
    df = _frame(2, 4, 3.0, n=20)
    land = landing_summary(df, _table(), seed=0, arms=("table", "baseline"))
    check = landing_checks(land, {"fraction": 1.0, "lo": 0.9, "hi": 1.0, "n": 20})[0]
    assert land["arms"]["table"]["tipped_over"]["hi"] > 0.2
    assert not check["pass"]


def test_the_other_checks():
    df = _frame(10, 40, 12.0)
    land = landing_summary(df, _table(20, 6), seed=0, arms=("table", "baseline"))
    checks = landing_checks(land, {"fraction": 0.92, "lo": 0.84, "hi": 0.96, "n": 100})
    got = {c["check"]: c["pass"] for c in checks}
    assert got == {
        "tip-over rate at most half the baseline's": True,
        "fallback cells": False,  # 6 of 20: 30 %
        "median |landing pitch| over the landings on wheels": False,  # 12 deg
        "no worse than the baseline on the scalarised objective": False,  # bound 84 %
        "crossing rate at least the baseline's": True,
        "travel overruns no more frequent than the baseline's": True,
    }
    land = landing_summary(_frame(10, 40, 9.0), _table(20, 5), seed=0,
                           arms=("table", "baseline"))
    assert all(c["pass"] for c in landing_checks(land, {"fraction": 0.9, "lo": 0.85,
                                                        "hi": 0.95, "n": 100}))


def test_landing_pitch_statistics_use_the_landings_on_wheels():
    df = _frame(10, 40, 3.0)
    df.loc[10:19, "landing_pitch_deg"] = -8.0  # magnitudes
    land = landing_summary(df, _table(), seed=0, arms=("table", "baseline"))
    d = land["arms"]["table"]["abs_landing_pitch_median_deg"]
    pitch = np.abs(df.loc[10:, "landing_pitch_deg"].to_numpy())
    assert d["n"] == 90 and d["value"] == np.median(pitch)
    assert (d["lo"], d["hi"]) == pytest.approx(bootstrap_median_interval(pitch, seed=0))
    m = land["arms"]["table"]["abs_landing_pitch_mean_deg"]
    assert m["value"] == pytest.approx(pitch.mean()) and m["lo"] <= m["value"] <= m["hi"]
    # no touchdown column: NaN, no points
    acc = land["arms"]["table"]["touchdown_accel_peak_median_m_s2"]
    assert math.isnan(acc["value"]) and acc["n"] == 0


def test_bootstrap_median_matches_scipy():
    from scipy.stats import bootstrap

    x = np.random.default_rng(1).gamma(2.0, size=60)
    ref = bootstrap((x,), np.median, n_resamples=2000, method="percentile",
                    rng=np.random.default_rng(3)).confidence_interval
    assert bootstrap_median_interval(x, seed=3) == pytest.approx((ref.low, ref.high))
    assert bootstrap_median_interval([1.0]) == (1.0, 1.0)
    assert all(math.isnan(v) for v in bootstrap_median_interval([]))


def test_fallback_fraction_counts_infeasible_and_fallback_scored_cells(plain):
    f = fallback_fraction(_table(20, 4))
    assert f == {"fraction": 0.2, "n_fallback": 4, "n_cells": 20}
    real = fallback_fraction(plain)
    assert real["n_fallback"] == int((~plain.frame["feasible"].to_numpy(bool)).sum())


def test_tipover_map_counts_every_point():
    df = _frame(30, 50, 3.0)
    m = tipover_map(df, "", bins=4)
    assert m["n"].sum() == 100 and m["rate"].shape == (4, 4)
    k = np.nansum(m["rate"] * m["n"])
    assert k == pytest.approx(30)
