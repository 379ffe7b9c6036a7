"""The verdict's numbers: the gate without a law, where the table acts, fallbacks by reason."""

import math

import numpy as np
import pandas as pd

from surrogate.report._verdict import acting, fallback_counts, verdict


def _summary(fraction, lo, hi, n):
    r = {"fraction": 0.1, "lo": 0.05, "hi": 0.2, "n": n}
    return {"no_worse": {"fraction": fraction, "lo": lo, "hi": hi, "n": n},
            "rates": {"tipped_over": {"table": r, "baseline": r}}}


def _points():
    return pd.DataFrame({
        "cav_ns_mm": [6.4, 6.4, 1.0, 2.0], "cav_baseline_ns_mm": 6.4,
        "torque_policy": ["hold-speed", "constant", "hold-speed", "constant"],
        "no_worse": [True, True, False, True],
        "improvement_delta_ec_j": [0.0, 1.0, -1.0, 3.0], "improvement_score": 0.5})


def _frame():
    return pd.DataFrame({
        "cav_ns_mm": [6.4, 6.4, 0.4, 1.0], "feasible": [False, True, True, True],
        "torque_policy": ["hold-speed", "hold-speed", "constant", "hold-speed"],
        "binding": ["none", "baseline", "p_tip;cav_min", "dxw"],
        "reason": ["no admissible setting: P(tip) fails; fallback", np.nan, np.nan, np.nan]})


def test_a_point_acts_when_its_decision_is_not_the_baselines():
    assert acting(_points(), 6.4).tolist() == [False, True, True, True]


def test_the_gate_without_a_law_is_the_no_worse_rule():
    frame, points = _frame(), _points()
    v = verdict(_summary(0.95, 0.9, 0.98, 200), points, frame, 6.4)
    assert v["gate"]["pass"] is True
    assert v["gate"]["lines"][0]["measured"].startswith("95.0 % [90.0, 98.0]")
    assert verdict(_summary(0.95, 0.80, 0.98, 200), points, frame, 6.4)["gate"]["pass"] is False
    assert verdict(_summary(0.85, 0.86, 0.9, 200), points, frame, 6.4)["gate"]["pass"] is False
    # two of four cells act: the one held at the baseline and the fallback do not
    assert "2 of 4 (50.0 %) cells" in v["lead"][0]
    assert "3 of 4 (75.0 %) verification points" in v["lead"][1]
    gains = {r[0]: r for r in v["gains"]}
    assert gains["ΔEc saved (J)"][1].startswith("1 ")  # mean of 1, -1, 3 where it acts
    assert gains["ΔEc saved (J)"][2].startswith("0.75 ")


def test_fallbacks_by_reason_and_binding_constraints_in_words():
    fb = fallback_counts(_frame())
    assert (fb["n"], fb["of"]) == (1, 4)
    assert fb["reasons"] == [["no admissible setting", "1"]]
    words = {r[0]: r[1] for r in fb["binding"]}
    assert words == {"kept the baseline": "1", "P(tip-over)": "1", "c_AV at its minimum": "1",
                     "wheel travel limit": "1"}
    assert not set(words) & {"p_tip", "cav_min", "baseline", "dxw"}
    assert math.isclose(float(fb["binding"][0][2].rstrip(" %")), 100 / 3, abs_tol=0.05)
