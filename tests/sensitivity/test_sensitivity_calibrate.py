"""Calibration recovers the parameters that generated its reference trials."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from surrogate.errors import InputError
from surrogate.sensitivity import vehicle_config
from surrogate.sensitivity.calibrate import CALIBRATION_METRICS, calibrate, check_reference
from surrogate.sim import simulate_row

TRUTH = {"mass_kg": 5.0, "cylinder_stroke_m": 0.012, "motor_torque_limit_nm": 1.0}
# hO (share of wr), vc, c_AV: high and low obstacles, fast and slow, soft and stiff
TRIALS = [(0.5, 12.0, 0.4), (0.9, 12.0, 0.4), (0.9, 9.0, 6.4), (0.5, 6.0, 0.4)]
# the metrics a rig measures directly; the apogee and the pitch rate after a
# tumble make the least-squares landscape rugged (local minima)
METRICS = ("delta_ec_j", "dxw_max_m", "speed_loss_m_s", "tau_max_nm")


@pytest.fixture(scope="module")
def reference():
    cfg = vehicle_config(TRUTH)
    rows = [simulate_row({"ho_m": h * 0.0745, "vc_m_s": v, "cav_ns_mm": c}, cfg)
            for h, v, c in TRIALS]
    df = pd.DataFrame(rows)
    assert (df["status"] == "ok").all()
    rng = np.random.default_rng(7)  # a 1 % measurement error on every metric
    for m in CALIBRATION_METRICS:
        df[m] = df[m] * (1 + 0.01 * rng.standard_normal(len(df)))
    return df


def test_calibration_recovers_mass_stroke_and_motor_limit_within_their_uncertainty(reference):
    fit = calibrate(reference, tuple(TRUTH), metrics=METRICS, jobs=2, max_evaluations=40)
    assert fit.rms < 0.5 * fit.rms_start
    for name, true in TRUTH.items():
        err = abs(fit.values[name] - true)
        assert np.isfinite(fit.std[name]) and fit.std[name] > 0, name
        assert err <= 3 * fit.std[name], (name, fit.values[name], fit.std[name])
        # and the uncertainty is informative: well under the plausible range
        lo, hi = fit.bounds[name]
        assert fit.std[name] < 0.15 * (hi - lo), name
    assert not fit.at_bound
    assert fit.config().vehicle.total_mass_kg == pytest.approx(fit.values["mass_kg"])


@pytest.mark.parametrize("frame, words", [
    (pd.DataFrame({"ho_m": [0.02], "vc_m_s": [6.0]}), ["cav_ns_mm"]),
    (pd.DataFrame({"ho_m": [0.02], "vc_m_s": [6.0], "cav_ns_mm": [1.6]}), ["no metric"]),
    (pd.DataFrame({"ho_m": [0.02], "vc_m_s": [6.0], "cav_ns_mm": [1.6], "cdwo_s": [0.01],
                   "status": ["failed"]}), ["no trial with status 'ok'"]),
], ids=["no-factor", "no-metric", "no-ok-row"])
def test_bad_references_are_one_line_errors(frame, words):
    with pytest.raises(InputError) as exc:
        check_reference(frame)
    assert "\n" not in str(exc.value) and all(w in str(exc.value) for w in words)
