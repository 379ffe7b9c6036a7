"""The flight law's parameters chosen on simulated crossings."""

import math

import pytest

from surrogate.errors import InputError
from surrogate.optimise.flight_tuning import FlightTuningGrid, score_rows, tune_flight_law
from surrogate.optimise.policy import BALLISTIC, PITCH, pitch_metric
from surrogate.sim import SimConfig


def _row(tip, wheels, pitch):
    return {"tipped_over": tip, "lands_on_wheels": wheels, "landing_pitch_deg": pitch}


def test_score_counts_tip_overs_and_landings():
    s = score_rows([_row(True, False, 170.0), _row(False, True, -3.0), _row(False, True, 5.0),
                    _row(False, False, math.nan)])
    assert s == {"trials": 4, "crossed": 4, "tipped_over": 1, "lands_on_wheels": 2,
                 "mean_abs_landing_pitch_deg": 4.0}
    assert math.isnan(score_rows([_row(True, False, 90.0)])["mean_abs_landing_pitch_deg"])


def test_an_unknown_search_parameter_is_refused(tmp_path):
    grid = FlightTuningGrid(search=(("gain", (1.0,)),))
    with pytest.raises(InputError, match="search parameter must be one of"):
        tune_flight_law(SimConfig(), grid, work=tmp_path)


def test_tuning_scores_every_candidate_and_picks_the_best(tmp_path):
    grid = FlightTuningGrid(ho_wr=(0.5,), vc_m_s=(9.0,), cav_ns_mm=1.6,
                            search=(("recover_after_s", (0.35, 0.05)),))
    out = tune_flight_law(SimConfig(), grid, work=tmp_path, jobs=1, progress=False)
    assert out.reference["score"]["trials"] == 1 and out.reference["params"] is None
    assert [c["params"]["recover_after_s"] for c in out.candidates] == [0.35, 0.05]
    ranks = [(-c["score"]["crossed"], c["score"]["tipped_over"], -c["score"]["lands_on_wheels"],
              c["score"]["mean_abs_landing_pitch_deg"]) for c in out.candidates]
    ranks = [(a, b, c, d if math.isfinite(d) else math.inf) for a, b, c, d in ranks]
    best = min(range(2), key=lambda i: ranks[i])
    # a tie keeps the starting value (the config's 0.25 is not among them: the first)
    assert out.params.recover_after_s == out.candidates[best]["params"]["recover_after_s"]
    again = tune_flight_law(SimConfig(), grid, work=tmp_path, jobs=1, progress=False)
    assert again.to_dict() == out.to_dict()  # deterministic, and from the store


class _Fits:
    def __init__(self, metrics):
        self.metrics = metrics


def test_the_optimiser_minimises_the_ballistic_pitch_rate_when_fitted():
    assert pitch_metric(_Fits((PITCH, PITCH + "@tau"))) == PITCH
    assert pitch_metric(_Fits((PITCH, BALLISTIC))) == PITCH  # both policies need it
    assert pitch_metric(_Fits((PITCH, BALLISTIC, BALLISTIC + "@tau"))) == BALLISTIC
