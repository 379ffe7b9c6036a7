"""The interval of the robust rules: ``constraint.interval``, resolved against the fits."""

from __future__ import annotations

import numpy as np
import pytest

from surrogate._typedconfig import replace
from surrogate.errors import InputError
from surrogate.optimise import OptimiseConfig, demo_fits, optimise_table
from surrogate.optimise.config import GridConfig

GRID = GridConfig(vc_m_s=(3.0, 6.0, 9.0, 12.0, 15.0), ho_pct_wr=(25.0, 50.0, 75.0, 100.0))


class Conformal:
    """Fits whose conformal interval is ``factor`` times as wide as their observation one
    (the latter unchanged), everything else the wrapped fits'."""

    interval_kinds = ("observation", "conformal")

    def __init__(self, fits, factor):
        self._fits, self.factor, self.kinds_asked = fits, factor, set()

    def __getattr__(self, name):
        return getattr(self._fits, name)

    def predict_interval(self, metric, ho_m, X, level=0.95, kind="observation"):
        self.kinds_asked.add(kind)
        lo, hi = self._fits.predict_interval(metric, ho_m, X, level=level, kind="observation")
        if kind != "conformal":
            return lo, hi
        mid, half = (lo + hi) / 2, (hi - lo) / 2
        return mid - self.factor * half, mid + self.factor * half


def _cfg(interval="auto", **kw):
    cfg = OptimiseConfig(grid=GRID)
    return replace(cfg, constraint=replace(cfg.constraint, interval=interval, **kw))


def test_the_default_is_auto_and_a_bad_choice_is_named():
    assert OptimiseConfig().constraint.interval == "auto"
    with pytest.raises(InputError, match="interval"):
        OptimiseConfig.from_dict({"constraint": {"interval": "bayesian"}})


def test_fits_without_conformal_intervals_keep_the_observation_table():
    fits = demo_fits()
    auto, obs = optimise_table(fits, _cfg()), optimise_table(fits, _cfg("observation"))
    assert auto.meta["interval_kind"] == obs.meta["interval_kind"] == "observation"
    assert auto.frame.equals(obs.frame)


def test_conformal_with_fits_lacking_it_is_a_one_line_error():
    with pytest.raises(InputError) as e:
        optimise_table(demo_fits(), _cfg("conformal"))
    msg = str(e.value)
    assert "\n" not in msg
    for word in ("constraint.interval", "'conformal'", "observation", "'auto'"):
        assert word in msg, msg


def test_the_travel_bound_uses_the_conformal_interval_where_the_fits_hold_it():
    plain = demo_fits()
    wide = Conformal(plain, factor=6.0)
    base = optimise_table(plain, _cfg())
    auto = optimise_table(wide, _cfg())
    assert auto.meta["interval_kind"] == "conformal" and "conformal" in wide.kinds_asked
    # the wider bound leaves more travel margin and changes decisions
    assert (auto.frame.dxw_margin_m > base.frame.dxw_margin_m + 1e-12).all()
    assert not np.allclose(auto.frame.cav_ns_mm, base.frame.cav_ns_mm) or \
        (~auto.frame.feasible).sum() > (~base.frame.feasible).sum()
    # asked for by name, the observation interval gives the plain fits' table
    obs = optimise_table(Conformal(plain, factor=6.0), _cfg("observation"))
    assert obs.meta["interval_kind"] == "observation"
    assert obs.frame.equals(base.frame)


@pytest.fixture(scope="module")
def policy_fits():
    from surrogate.surfaces import FitSet
    from surrogate.surfaces.synthetic import synthetic_dataset

    df = synthetic_dataset(torque_levels_nm=np.linspace(0.0, 1.2, 7))
    return FitSet.fit_dataset(df, seed=0, cv_folds=5)


def test_the_policy_rules_use_the_conformal_interval(policy_fits):
    """Torque policies: the travel bound and the significant-gain rule take the conformal
    interval; a wider one keeps more cells at the baseline or leaves them infeasible."""
    cfg = replace(OptimiseConfig(), grid=replace(OptimiseConfig().grid,
                                                 vc_m_s=(3.0, 6.0, 9.0, 12.0, 15.0)))
    base = optimise_table(policy_fits, cfg)
    assert "torque_policy" in base.frame and base.meta["interval_kind"] == "observation"
    wide = Conformal(policy_fits, factor=8.0)
    conf = optimise_table(wide, cfg)
    assert conf.meta["interval_kind"] == "conformal" and wide.kinds_asked == {"conformal"}
    kept = [t.frame.binding.str.contains("baseline").sum() + (~t.frame.feasible).sum()
            for t in (base, conf)]
    assert kept[1] > kept[0], kept
    assert not conf.frame[["cav_ns_mm", "torque_policy"]].equals(
        base.frame[["cav_ns_mm", "torque_policy"]])
    obs = optimise_table(Conformal(policy_fits, 8.0), replace(cfg, constraint=replace(
        cfg.constraint, interval="observation")))
    assert obs.frame.equals(base.frame)
