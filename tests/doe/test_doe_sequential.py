"""The sequential design: deterministic, within budget, new heights at band midpoints,
trials snapped to fitted heights and spread by the distance floor."""

import numpy as np
import pytest

from surrogate.doe.sequential import (
    SearchBox,
    band_scores,
    choose_batch,
    level_batch,
    point_residuals,
    snap_to_levels,
)
from surrogate.errors import InputError

LEVELS = np.array([0.018625, 0.03725, 0.0596, 0.06705, 0.0745])


def _points(n=60, seed=0):
    rng = np.random.default_rng(seed)
    tau = np.where(rng.random(n) < 0.5, np.nan, rng.uniform(0, 1.2, n))
    return {"ho_m": rng.uniform(LEVELS[0], LEVELS[-1], n), "vc_m_s": rng.uniform(3, 15, n),
            "cav_ns_mm": np.exp(rng.uniform(np.log(0.4), np.log(6.4), n)), "tau_nm": tau}


def _batch(points, residual, **kw):
    args = dict(budget=120, box=SearchBox(), new_level_trials=85, seed=3)
    return choose_batch(points, residual, LEVELS, **{**args, **kw})


def test_the_same_seed_gives_the_same_batch_and_another_seed_another():
    pts = _points()
    res = np.linspace(0, 1, 60)
    assert _batch(pts, res).points == _batch(pts, res).points
    assert _batch(pts, res).points != _batch(pts, res, seed=4).points


@pytest.mark.parametrize("budget", [1, 20, 85, 120, 300], ids=lambda b: f"budget{b}")
def test_the_budget_is_never_exceeded(budget):
    batch = _batch(_points(), np.ones(60), budget=budget)
    assert len(batch.points) <= budget
    assert batch.n_new_level + batch.n_existing == len(batch.points)


def test_a_new_level_gets_its_whole_batch_at_the_midpoint_of_the_worst_band():
    pts = _points()
    res = np.where((pts["ho_m"] > LEVELS[1]) & (pts["ho_m"] < LEVELS[2]), 5.0, 0.1)
    batch = _batch(pts, res)
    mid = 0.5 * (LEVELS[1] + LEVELS[2])
    assert batch.new_level_m == pytest.approx(mid)
    at_new = [p for p in batch.points if p["ho_m"] == pytest.approx(mid)]
    assert len(at_new) == batch.n_new_level == 85
    hold = sum(p["tau_nm"] is None for p in at_new)
    assert hold == 25  # a Table-1 level's hold-speed trials, the rest constant torque
    assert all(0.0 <= p["tau_nm"] <= 1.2 for p in at_new if p["tau_nm"] is not None)
    assert all(3.0 <= p["vc_m_s"] <= 15.0 and 0.4 <= p["cav_ns_mm"] <= 6.4 for p in at_new)


def test_no_new_level_when_the_budget_cannot_hold_one_or_the_band_is_narrow():
    pts = _points()
    assert _batch(pts, np.ones(60), budget=40).new_level_m is None
    assert _batch(pts, np.ones(60), min_band_m=0.05).new_level_m is None


def test_every_other_trial_lies_at_a_fitted_height():
    batch = _batch(_points(), np.linspace(0, 1, 60), new_level_trials=0)
    assert batch.new_level_m is None
    for p in batch.points:
        assert np.min(np.abs(LEVELS - p["ho_m"])) < 1e-12


def test_snapping_takes_the_nearest_fitted_height():
    assert snap_to_levels([0.02, 0.05, 0.064, 0.074], LEVELS).tolist() == [
        0.018625, 0.0596, 0.06705, 0.0745]


def test_chosen_trials_of_one_height_and_policy_keep_the_minimum_distance():
    box = SearchBox()
    batch = _batch(_points(), np.ones(60), new_level_trials=0, min_distance=0.3)
    pts = batch.points
    for i, a in enumerate(pts):
        for b in pts[:i]:
            same = a["ho_m"] == b["ho_m"] and (a["tau_nm"] is None) == (b["tau_nm"] is None)
            if same:
                ua = box.scaled([a["vc_m_s"]], [a["cav_ns_mm"]], [a["tau_nm"] or 0.0])
                ub = box.scaled([b["vc_m_s"]], [b["cav_ns_mm"]], [b["tau_nm"] or 0.0])
                assert np.linalg.norm(ua - ub) >= batch.distance - 1e-12
    assert 0.3 / 16 <= batch.distance <= 0.3


def test_a_floor_that_leaves_the_budget_unspent_is_lowered_until_it_is_spent():
    pts = _points()
    wide = _batch(pts, np.ones(60), new_level_trials=0, budget=40, min_distance=0.05)
    assert len(wide.points) == 40 and wide.distance == 0.05  # the floor allowed the budget
    tight = _batch(pts, np.ones(60), new_level_trials=0, budget=250, min_distance=0.3)
    assert len(tight.points) == 250 and tight.distance < 0.3
    # the first pass at the full floor is kept: the trials it took come first
    first = _batch(pts, np.ones(60), new_level_trials=0, budget=1, min_distance=0.3)
    assert tight.points[0] == first.points[0]


def test_the_worst_points_times_width_come_first():
    pts = _points()
    res = np.zeros(60)
    res[7] = 1.0
    batch = _batch(pts, res, budget=1, new_level_trials=0, jitter=0)
    assert batch.points[0]["vc_m_s"] == pytest.approx(pts["vc_m_s"][7])
    # a width that is nil there moves the choice elsewhere
    res[9] = 0.5

    def width(ho, vc, cav, tau):
        return np.where(np.isclose(vc, pts["vc_m_s"][7]), 0.0, 1.0)

    batch = _batch(pts, res, budget=1, new_level_trials=0, jitter=0, width=width)
    assert batch.points[0]["vc_m_s"] == pytest.approx(pts["vc_m_s"][9])


def test_residuals_max_or_sum_and_bands():
    err = {"a": np.array([1.0, 0.0]), "b": np.array([0.0, 2.0])}
    val = {"a": np.array([1.0, 1.0]), "b": np.array([2.0, 2.0])}
    assert point_residuals(err, val).tolist() == [1.0, 1.0]
    assert point_residuals(err, val, "sum").tolist() == [1.0, 1.0]
    with pytest.raises(InputError, match="combine"):
        point_residuals(err, val, "mean")
    assert [b["n"] for b in band_scores([0.02, 0.07], [1, 1], LEVELS)] == [1, 0, 0, 1]


def test_level_batch_without_torque_holds_the_speed():
    pts = level_batch(0.05, 16, SearchBox(torque=False), seed=0)
    assert len(pts) == 16 and all(p["tau_nm"] is None for p in pts)


def test_a_point_at_an_interior_fitted_height_is_in_the_band_below_as_in_verify():
    from surrogate.verify.prediction import height_bands

    # at each fitted height, at both ends and outside the fitted range
    ho = np.r_[LEVELS, 0.5 * (LEVELS[:-1] + LEVELS[1:]), 0.01, 0.08]
    scores = band_scores(ho, np.arange(ho.size, dtype=float), LEVELS)
    masks = list(height_bands(ho, LEVELS, 0.0745).values())
    assert [b["n"] for b in scores] == [int(m.sum()) for m in masks] == [3, 2, 2, 2]
    # the interior height 0.03725 scores in the band below it (0.018625-0.03725)
    assert scores[0]["score"] == pytest.approx(np.mean([0, 1, 5]))
    assert scores[1]["score"] == pytest.approx(np.mean([2, 6]))
