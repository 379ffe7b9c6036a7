"""Which interval a rule uses: ``auto``, ``observation`` or ``conformal`` against the fits;
and the held-out validation's coverage of it."""

from __future__ import annotations

import numpy as np
import pytest

from surrogate.errors import InputError
from surrogate.surfaces import FitSet
from surrogate.surfaces.interval_kind import interval_kinds, resolve_interval_kind
from surrogate.surfaces.synthetic import synthetic_dataset
from surrogate.surfaces.validation import VALIDATION_COLUMNS, validate_heldout


class _Kinds:
    def __init__(self, kinds):
        self.interval_kinds = kinds


@pytest.mark.parametrize(("kinds", "requested", "want"), [
    (None, "auto", "observation"),
    (("observation",), "auto", "observation"),
    (("observation", "conformal"), "auto", "conformal"),
    (("observation", "conformal"), "observation", "observation"),
    (("observation", "conformal"), "conformal", "conformal"),
], ids=["no-attribute", "observation-only", "auto-conformal", "asked-observation",
        "asked-conformal"])
def test_resolution(kinds, requested, want):
    fits = object() if kinds is None else _Kinds(kinds)
    assert resolve_interval_kind(fits, requested) == want


def test_conformal_without_it_names_the_option_the_rule_and_the_fix():
    with pytest.raises(InputError) as e:
        resolve_interval_kind(_Kinds(("observation",)), "conformal", option="constraint.interval")
    msg = str(e.value)
    assert "\n" not in msg and msg.startswith("constraint.interval = 'conformal'")
    assert "hold only observation" in msg and "set constraint.interval = 'auto'" in msg
    with pytest.raises(InputError, match="must be one of auto, observation, conformal"):
        resolve_interval_kind(object(), "gaussian")


def test_kinds_of_fits_that_do_not_say():
    assert interval_kinds(object()) == ("observation",)
    assert interval_kinds(_Kinds(["observation", "conformal"])) == ("observation", "conformal")


@pytest.fixture(scope="module")
def fits():
    return FitSet.fit_dataset(synthetic_dataset(seed=0), select=False)


@pytest.fixture(scope="module")
def heldout():
    return synthetic_dataset(seed=11, ho_levels_m=(0.03, 0.05, 0.0745, 0.09),
                             vc_levels_m_s=(4.5, 7.5, 10.5, 13.5),
                             cav_levels_ns_mm=(0.6, 1.2, 2.4, 4.8))


class _Conformal:
    """Real fits with a conformal interval of zero width (it covers nothing)."""

    interval_kinds = ("observation", "conformal")

    def __init__(self, fits):
        self._fits = fits

    def __getattr__(self, name):
        return getattr(self._fits, name)

    def predict_interval(self, metric, ho_m, X, level=0.95, kind="observation"):
        if kind == "conformal":
            y = self._fits.predict(metric, ho_m, X)
            return y, y
        return self._fits.predict_interval(metric, ho_m, X, level, kind)


def test_heldout_coverage_columns(fits, heldout):
    from scipy.stats import binomtest

    table, _ = validate_heldout(fits, heldout)
    assert list(table.columns) == list(VALIDATION_COLUMNS)
    assert (table.interval_kind == "observation").all()
    for r in table.itertuples():
        k = round(r.coverage95 * r.n)
        ci = binomtest(k, r.n).proportion_ci(method="wilson")
        assert (r.coverage95_lo, r.coverage95_hi) == pytest.approx((ci.low, ci.high))
        assert r.width95_mean > 0
        want = None if r.n < 20 else bool(0.90 <= r.coverage95 <= 0.99)
        assert r.in_range == want
    # every band, and the rows over all heights, per metric
    assert set(table.metric) == set(fits.metrics)
    assert table.groupby("metric").size().min() >= 2


def test_heldout_coverage_of_the_conformal_interval(fits, heldout):
    conf = _Conformal(fits)
    auto, _ = validate_heldout(conf, heldout)
    assert (auto.interval_kind == "conformal").all()
    assert np.allclose(auto.coverage95, 0.0) and np.allclose(auto.width95_mean, 0.0)
    obs, _ = validate_heldout(conf, heldout, kind="observation")
    plain, _ = validate_heldout(fits, heldout)
    assert obs.equals(plain)
    with pytest.raises(InputError, match="interval kind"):
        validate_heldout(fits, heldout, kind="conformal")
