"""The report's "Are the intervals right?" section: coverage held-out and in closed loop,
marked outside 90-99 %, and the models the decisions use when the fits say."""

from __future__ import annotations

import json
import math
from pathlib import Path
from types import SimpleNamespace

import pandas as pd
import pytest

from surrogate.report import _intervals, _page

WR = 0.0745


class _Ctx:
    def __init__(self, run_dir):
        self.run_dir = Path(run_dir)
        self.study = SimpleNamespace(simulator={})

    def path(self, *parts):
        return self.run_dir.joinpath(*parts)


def _stats(cov, n):
    return {"coverage": cov, "coverage_lo": cov - 0.05, "coverage_hi": min(cov + 0.03, 1.0),
            "mean_width": 1.0, "n": n, "in_range": None if n < 20 else 0.9 <= cov <= 0.99}


def _write_summary(run_dir):
    (run_dir / "verify").mkdir(parents=True)
    cov = {"kind": "observation", "level": 0.95, "range": [0.9, 0.99],
           "metrics": {"delta_ec_j": _stats(0.6, 199), "dxw_max_m": _stats(0.95, 199)},
           "by_band": {"25-50 % wr": {"delta_ec_j": _stats(0.5, 65),
                                      "dxw_max_m": _stats(0.8, 10)}}}
    (run_dir / "verify" / "verify.summary.json").write_text(json.dumps(
        {"interval_coverage": cov}))


def _write_validation(run_dir):
    (run_dir / "fit").mkdir(parents=True, exist_ok=True)
    rows = [("delta_ec_j", math.nan, math.nan, 40, 0.925), ("delta_ec_j", WR * 0.25,
             WR * 0.5, 30, 0.8), ("dxw_max_m", WR * 0.5, WR * 0.5, 25, 1.0)]
    pd.DataFrame([{"metric": m, "ho_low_m": a, "ho_high_m": b, "n": n, "coverage95": c,
                   "coverage95_lo": c - 0.1, "coverage95_hi": min(c + 0.05, 1.0),
                   "width95_mean": 1.0, "in_range": None, "interval_kind": "observation"}
                  for m, a, b, n, c in rows]).to_csv(run_dir / "fit" / "validation.csv",
                                                     index=False)


def test_nothing_to_show_gives_no_section(tmp_path):
    assert _intervals.intervals_body(_Ctx(tmp_path)) == ""


def test_a_run_without_a_heldout_set_has_the_closed_loop_column_only(tmp_path):
    _write_summary(tmp_path)
    body = _intervals.intervals_body(_Ctx(tmp_path))
    assert "closed-loop points" in body and "held-out trials" not in body


def test_closed_loop_and_heldout_coverage_marked_outside_the_range(tmp_path):
    _write_summary(tmp_path)
    _write_validation(tmp_path)
    body = _intervals.intervals_body(_Ctx(tmp_path))
    rows = body.split("<tr>")[2:]
    assert len(rows) == 5  # 3 held-out rows, of which 2 also in closed loop; 2 closed-loop only
    first = rows[0]
    assert "all heights" in first and "92.5 % [82.5, 97.5] (n 40)" in first
    assert "60.0 %" in first and first.count("outside 90–99 %") == 1  # the closed loop's
    band = next(r for r in rows if "25-50 % wr" in r and "ΔEc" in r)
    assert band.count("outside 90–99 %") == 2
    few = next(r for r in rows if "25-50 % wr" in r and "Δx_w" in r)
    assert "80.0 %" in few and "outside" not in few  # n 10: too few to tell
    assert "held-out: observation; closed loop: observation" in body
    assert "Which model" not in body


def test_the_section_follows_the_validation_before_the_appendix(tmp_path, monkeypatch):
    from surrogate.report import _fits, _sections

    for mod, names in ((_sections, ("table_figures", "trial_figure", "trends_table",
                                    "labelled_csv", "closed_loop_figures")),
                       (_fits, ("coefficient_tables",)), (_page, ("_fit_body",))):
        for name in names:
            monkeypatch.setattr(mod, name, lambda *a, **k: "")
    _write_summary(tmp_path)
    ctx = _Ctx(tmp_path)
    ctx.study = SimpleNamespace(simulator={}, verify=SimpleNamespace(points=5),
                                doe=SimpleNamespace(heldout=False),
                                report=SimpleNamespace(trial_ho_wr=0.5, trial_vc_m_s=9.0),
                                optimise={})
    ids = [s.id for s in _page._sections_of(ctx)]
    assert ids.index("intervals") == ids.index("trends") + 1  # no held-out validation here
    assert ids.index("intervals") + 1 == ids.index("coefficients")


@pytest.fixture(scope="module")
def fits_json(tmp_path_factory):
    from surrogate.surfaces import FitSet
    from surrogate.surfaces.synthetic import synthetic_dataset

    path = tmp_path_factory.mktemp("fits") / "fit" / "fits.json"
    path.parent.mkdir()
    FitSet.fit_dataset(synthetic_dataset(seed=0), select=False).to_json(path)
    return path


def test_the_decision_table_is_shown_when_the_fits_have_one(fits_json, monkeypatch):
    from surrogate.surfaces.fitset import FitSet

    ctx = _Ctx(fits_json.parent.parent)
    assert _intervals.intervals_body(ctx) == ""  # today's fits: no decision table
    frame = pd.DataFrame({"metric": ["delta_ec_j", "cdwo_s"], "model": ["poly", "gp"],
                          "cv_rmse": [1.25, 0.004]})
    monkeypatch.setattr(FitSet, "decision_table", lambda self: frame, raising=False)
    body = _intervals.intervals_body(ctx)
    assert "Which model the decisions use" in body
    assert "ΔEc (J)" in body and "gp" in body and "1.25" in body
