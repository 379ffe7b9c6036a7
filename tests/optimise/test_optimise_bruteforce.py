"""Every cell's optimum is at least as good as a dense brute-force search."""

import numpy as np
import pytest
from optimise_fakefits import random_fits

from surrogate.optimise.config import ConstraintConfig, OptimiseConfig
from surrogate.optimise.fits import demo_fits
from surrogate.optimise.methods import (
    AchievementScalarisation,
    SingleObjective,
    WeightedSum,
    objective_ranges,
    solve,
)
from surrogate.optimise.pareto import lexicographic
from surrogate.optimise.table import cell_problems

REL = 1e-9


def _grid(p, n_cav, n_tau):
    cav = np.linspace(*p.cav_bounds, n_cav)
    if p.scaled()["two_d"]:
        lo, hi = p.tau_range
        C, T = np.meshgrid(cav, np.linspace(lo, hi, n_tau), indexing="ij")
        return np.stack([C.ravel(), T.ravel()], axis=1)
    return cav[:, None]


def _brute(p, scal, norm, bounds=None, n_cav=10001, n_tau=200):
    X = _grid(p, n_cav if not p.scaled()["two_d"] else 200, n_tau)
    ev = p.evaluate(X)
    ok = ev["G"][:, 0] <= 0
    for k, ub in (bounds or {}).items():
        ok &= ev["F"][:, k] <= ub
    if not ok.any():
        return np.inf
    return float(scal(norm(ev["F"][ok])).min())


def _check_cell(p, scal, norm, S, bounds=None):
    sol = solve(p, scal, norm, S, bounds=bounds)
    bf = _brute(p, scal, norm, bounds)
    if sol is None:
        assert not np.isfinite(bf)
        return
    X = [[sol.cav_ns_mm, sol.tau_nm]] if p.tau_optimised else [[sol.cav_ns_mm]]
    ev = p.evaluate(X)
    direct = float(scal(norm(ev["F"]))[0])
    # reported value is the true value at the reported point, which is feasible
    assert direct == pytest.approx(sol.value, rel=1e-9, abs=1e-9)
    assert ev["G"][0, 0] <= 1e-9 * p.dxw_limit_m
    assert direct <= bf + REL * max(1.0, abs(bf)), (p.vc_m_s, p.ho_m, direct, bf)


SCALS = {
    "weighted_sum": WeightedSum((1.0, 1.0, 1.0)),
    "weighted_sum_pitch": WeightedSum((0.2, 3.0, 0.5)),
    "asf": AchievementScalarisation((1.0, 1.0, 1.0), (0.0, 0.0, 0.0), 1e-4),
    "asf_ref": AchievementScalarisation((1.0, 2.0, 0.5), (0.1, 0.2, 0.3), 1e-3),
    "pitch_only": SingleObjective(1),
}


@pytest.mark.parametrize("name", list(SCALS), ids=list(SCALS))
def test_paper_fits_default_table_beats_brute_force(name):
    scal = SCALS[name]
    cells = cell_problems(demo_fits(), OptimiseConfig())
    n = 0
    for row in cells:
        for p in row:
            S = p.feasible_set()
            if S.size == 0:
                continue
            _check_cell(p, scal, objective_ranges(p, S), S)
            n += 1
    assert n >= 390


@pytest.mark.parametrize("seed", range(6))
def test_random_fits_beat_brute_force(seed):
    fits = random_fits(seed)
    cells = cell_problems(fits, OptimiseConfig(), vc=[3.0, 7.3, 11.0, 15.0],
                          ho=[0.02, 0.05, 0.07])
    for row in cells:
        for p in row:
            S = p.feasible_set()
            if S.size == 0:
                continue
            norm = objective_ranges(p, S)
            for scal in SCALS.values():
                _check_cell(p, scal, norm, S)


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("tau_degree", [1, 2, 3])
def test_torque_aware_beats_200x200_brute_force(seed, tau_degree):
    fits = random_fits(100 + seed, torque=True, tau_degree=tau_degree)
    cells = cell_problems(fits, OptimiseConfig(), vc=[4.0, 12.0], ho=[0.02, 0.045])
    checked = 0
    for row in cells:
        for p in row:
            assert p.tau_optimised
            S = p.feasible_set()
            if S.size == 0 or not p.scaled()["two_d"]:
                continue
            norm = objective_ranges(p, S)
            for scal in SCALS.values():
                _check_cell(p, scal, norm, S)
            checked += 1
    assert checked >= 1


def test_demo_torque_aware_table_beats_brute_force():
    cells = cell_problems(demo_fits(torque_factor=True), OptimiseConfig(),
                          vc=[3.0, 9.0, 15.0], ho=[0.019, 0.04, 0.06])
    for row in cells:
        for p in row:
            S = p.feasible_set()
            if S.size and p.scaled()["two_d"]:
                norm = objective_ranges(p, S)
                for scal in SCALS.values():
                    _check_cell(p, scal, norm, S)


@pytest.mark.parametrize("seed", range(3))
def test_objective_bounds_beat_brute_force(seed):
    for torque in (False, True):
        fits = random_fits(200 + seed, torque=torque)
        cells = cell_problems(fits, OptimiseConfig(), vc=[5.0, 13.0], ho=[0.03])
        for row in cells:
            for p in row:
                S = p.feasible_set()
                if S.size == 0:
                    continue
                norm = objective_ranges(p, S)
                for k in range(3):
                    b = {j: norm.lo[j] + 0.4 * norm.scale[j] for j in range(3) if j != k}
                    _check_cell(p, SingleObjective(k), norm, S, bounds=b)


def test_lexicographic_last_stage_beats_brute_force():
    fits = random_fits(7)
    cells = cell_problems(fits, OptimiseConfig(), vc=[6.0, 14.0], ho=[0.03, 0.06])
    for row in cells:
        for p in row:
            S = p.feasible_set()
            if S.size == 0:
                continue
            norm = objective_ranges(p, S)
            sol = lexicographic(p, norm, [0, 1, 2], 0.1)
            b = sol.extra["bounds"]
            bf = _brute(p, SingleObjective(2), norm, b)
            assert norm(sol.F)[2] <= bf + REL * max(1.0, abs(bf))


def _paper_data_fits():
    """The paper's polynomials fitted per height by OLS on data/paper.csv."""
    from pathlib import Path

    import pandas as pd

    from surrogate.optimise import PolynomialFits

    path = Path(__file__).resolve().parents[2] / "data" / "paper.csv"
    if not path.exists():
        pytest.skip("data/paper.csv not present")
    df = pd.read_csv(path)
    df = df[df["status"] == "ok"]
    terms = {"delta_ec_j": [(0, 0), (1, 0), (0, 1), (2, 0), (1, 1)],
             "pitch_rate_t2_rad_s": [(0, 0), (1, 0), (0, 1), (2, 0), (1, 1), (0, 2), (3, 0),
                                     (2, 1), (1, 2)],
             "cdwo_s": [(0, 0), (1, 0), (0, 1), (2, 0), (1, 1), (0, 2), (2, 1), (1, 2), (0, 3)],
             "dxw_max_m": [(0, 0), (1, 0), (0, 1), (2, 0), (1, 1), (0, 2)]}
    levels = sorted(df["ho_m"].unique())
    models = {}
    for m, t in terms.items():
        e = np.array(t)
        coef = []
        for h in levels:
            d = df[np.isclose(df["ho_m"], h)]
            X = d[["vc_m_s", "cav_ns_mm"]].to_numpy()
            Z = (X[:, None, :] ** e[None]).prod(-1)
            coef.append(np.linalg.lstsq(Z, d[m].to_numpy(), rcond=None)[0])
        models[m] = {"variables": ("vc_m_s", "cav_ns_mm"), "exponents": t, "coef": coef}
    return PolynomialFits(levels, models, 0.04, {"vc_m_s": (3, 15), "cav_ns_mm": (0.4, 6.4)})


@pytest.mark.parametrize("name", ["weighted_sum", "asf", "pitch_only"])
def test_fits_of_the_paper_campaign_beat_brute_force(name):
    cells = cell_problems(_paper_data_fits(),
                          OptimiseConfig(constraint=ConstraintConfig(margin="none")))
    n = 0
    for row in cells:
        for p in row:
            S = p.feasible_set()
            if S.size:
                _check_cell(p, SCALS[name], objective_ranges(p, S), S)
                n += 1
    assert n >= 390
