"""The landing part of report.html: verdict first, maps, pitch against time, the sweep."""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest

from surrogate.control.flight import FlightLawParams
from surrogate.control.flight_meta import flight_meta
from surrogate.crossing_table import CrossingTable
from surrogate.optimise import OptimiseConfig, demo_fits, optimise_table
from surrogate.optimise.config import GridConfig
from surrogate.report import _landing, _page
from surrogate.stages import verify_closed_loop
from surrogate.verify import VerifyOptions

CFG = OptimiseConfig(grid=GridConfig(vc_m_s=(3.0, 6.0, 9.0, 12.0, 15.0),
                                     ho_pct_wr=(25.0, 50.0, 75.0, 100.0)))


def flying(trial, config):
    """Stand-in: flies above 8 m/s, tips over above 10 m/s without the law, 14 with it."""
    v, law = trial["vc_m_s"], bool(trial.get("flight"))
    tip = v > (14.0 if law else 10.0)
    return {"status": "ok", "crossed": not tip, "dxw_exceeds_limit": False, "tipped_over": tip,
            "lands_on_wheels": not tip, "landing_pitch_deg": 3.0 if not tip else math.nan,
            "airborne_s": 0.1 if v > 8.0 else 0.0, "delta_ec_j": v,
            "pitch_rate_t2_rad_s": 0.3 * v, "cdwo_s": 0.02, "dxw_max_m": 0.01,
            "touchdown_accel_peak_m_s2": 25.0 if not tip else math.nan}


def _traces(table, sim_config, points, *args):
    t = np.linspace(0.0, 0.6, 61)
    arm = {"t_s": t, "pitch_deg": 20 * np.sin(5 * t), "takeoff_s": 0.1, "landing_s": 0.4,
           "tipped_over": False, "landing_pitch_deg": 3.0, "status": "ok"}
    return [{"vc_m_s": v, "ho_m": h, "arms": {"table": arm, "baseline": dict(arm,
             tipped_over=True, landing_pitch_deg=170.0)}} for v, h in points]


class _Ctx:
    def __init__(self, run_dir):
        self.run_dir = run_dir

    def path(self, *parts):
        return self.run_dir.joinpath(*parts)


@pytest.fixture()
def run_dir(tmp_path, monkeypatch):
    import surrogate.verify.traces as traces

    monkeypatch.setattr(traces, "pitch_traces", _traces)
    base = optimise_table(demo_fits(), CFG)
    table = CrossingTable(base.frame.copy(), base.vc_m_s, base.ho_m,
                          {**base.meta, "flight": flight_meta(FlightLawParams(), 6.0, 242.0,
                                                              1.2)})
    (tmp_path / "optimise").mkdir()
    (tmp_path / "verify").mkdir()
    table.to_csv(tmp_path / "optimise" / "table.csv")
    opts = VerifyOptions(points=40, seed=1, landing_sweep_points=20,
                         landing_sweep_rotor_inertia_factors=(0.0,))
    verify_closed_loop(table, opts, simulate=flying, out=tmp_path / "verify" / "verify.csv")
    return tmp_path


def test_the_verify_section_leads_with_the_landing_verdict(run_dir):
    text = "\n".join(_page._verify_parts(_Ctx(run_dir)))
    heads = [h for h in re.findall(r"<h[23]>(.*?)</h[23]>", text)]
    assert heads[:4] == ["Landing on the wheels: the verdict",
                         "Tip-over over speed and height", "Pitch against time",
                         "The landing against the drive and the sensors"]
    assert text.index("Landing verdict") < text.index("Each point is simulated")
    for check in ("tip-over rate at most half the baseline", "fallback cells",
                  "median |landing pitch|", "no worse than the baseline",
                  "crossing rate at least", "travel overruns"):
        assert check in text, check
    for quantity in ("tip-over rate (%)", "landings on wheels (%)",
                     "median peak touchdown vertical acceleration (g)"):
        assert quantity in text
    assert "law (the baseline&#x27;s decisions and the flight law)" in text
    figures = re.findall(r"<figure>(.*?)</figure>", text, flags=re.S)
    assert len(figures) >= 3
    for f in figures:
        caption = re.sub(r"<[^>]+>", "", re.search(r"<figcaption>(.*?)</figcaption>", f,
                                                   flags=re.S).group(1))
        assert len(caption.split()) >= 15
    cells = re.findall(r"<td[^>]*>(.*?)</td>", text)
    assert not [c for c in cells if c.strip() in ("None", "nan", "NaN")]
    summary = json.loads((run_dir / "verify" / "verify.summary.json").read_text())
    assert [r["kind"] for r in summary["landing"]["sweep"]][:3] == [
        "nominal", "no_load_speed", "no_load_speed"]
    # no flattened keys: the summary is shown in labelled tables
    assert " · " not in text


def test_the_verdict_with_a_law_is_the_landing_checks(run_dir):
    import pandas as pd

    from surrogate.report._verdict import verdict

    summary = json.loads((run_dir / "verify" / "verify.summary.json").read_text())
    v = verdict(summary, pd.read_csv(run_dir / "verify" / "verify.csv"),
                pd.read_csv(run_dir / "optimise" / "table.csv"), 6.4)
    assert v["gate"]["pass"] is summary["landing"]["pass"]
    assert [c["check"] for c in v["gate"]["lines"]] == [
        c["check"] for c in summary["landing"]["checks"]]
    assert "flight law" in v["gate"]["rule"]
    assert [r[0] for r in v["safety"]][:3] == ["tip-over rate", "crossing rate",
                                             "travel-overrun rate"]
    # the stand-in tips over above 14 m/s with the law, above 10 without
    t = summary["rates"]["tipped_over"]["table"]["fraction"]
    assert v["safety"][0][1].startswith(f"{100 * t:.1f} %")
    assert v["lead"] and "verification points" in v["lead"][-1]


def test_a_table_without_a_law_has_no_landing_part(tmp_path):
    (tmp_path / "verify").mkdir()
    verify_closed_loop(optimise_table(demo_fits(), CFG), VerifyOptions(points=5, seed=1),
                       simulate=flying, out=tmp_path / "verify" / "verify.csv")
    summary = json.loads((tmp_path / "verify" / "verify.summary.json").read_text())
    assert _landing.landing_parts(_Ctx(tmp_path), summary) == []
    text = "\n".join(_page._verify_parts(_Ctx(tmp_path)))
    assert "Landing" not in text
