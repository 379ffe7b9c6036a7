"""Exact Pareto fronts of one cell: the non-dominated filter, hypervolume against dense ones."""

import numpy as np
import pytest
from optimise_fakefits import WR, random_fits

from surrogate.optimise.cell import cell_study
from surrogate.optimise.pareto import (
    epsilon_front,
    exact_front,
    front_hypervolume,
    front_igd,
    nondominated,
)


def _brute_nondominated(F):
    keep = []
    for i in range(F.shape[0]):
        dom = (F <= F[i]).all(axis=1) & (F < F[i]).any(axis=1)
        if dom.any():
            continue
        if any(np.array_equal(F[i], F[j]) for j in keep):
            continue
        keep.append(i)
    return np.array(keep, dtype=int)


@pytest.mark.parametrize("m", [2, 3])
def test_nondominated_equals_the_definition(m):
    rng = np.random.default_rng(m)
    for _ in range(20):
        F = rng.integers(0, 6, size=(300, m)).astype(float)  # many ties and duplicates
        assert np.array_equal(nondominated(F, tol=0.0), _brute_nondominated(F))
    F = rng.normal(size=(400, m))
    assert np.array_equal(nondominated(F), _brute_nondominated(F))


def test_nondominated_tolerance_merges_near_duplicates():
    F = np.array([[0.0, 1.0], [1e-14, 1.0 - 1e-14], [1.0, 0.0]])
    assert nondominated(F, tol=0.0).tolist() == [0, 1, 2]
    assert nondominated(F, tol=1e-12).tolist() == [0, 2]


CELLS = [(12.0, 0.8 * WR), (6.0, 0.5 * WR)]


@pytest.fixture(scope="module", params=[False, True], ids=["cav", "cav-tau"])
def studies(request):
    fits = random_fits(1, torque=request.param)
    return [cell_study(fits, vc, ho, points=4001) for vc, ho in CELLS]


def test_front_reaches_the_dense_reference(studies):
    for st in studies:
        assert st.norm is not None and st.optimum is not None
        ref = exact_front(st.problem, points=100001)
        hv, hv_ref = st.hypervolume, front_hypervolume(ref.F, st.norm)
        assert hv_ref > 0.1
        assert hv >= 0.99 * hv_ref, (hv, hv_ref)
        assert front_igd(st.front.F, ref.F, st.norm) < 1e-3
        # the sparse epsilon-constraint front is never better than the dense one
        eps = epsilon_front(st.problem, st.norm, points=7)
        assert front_hypervolume(eps.F, st.norm) <= hv + 1e-9


def test_front_points_are_feasible_and_mutually_nondominated(studies):
    for st in studies:
        p, fr = st.problem, st.front
        X = fr.X if p.tau_optimised else fr.X[:, :1]
        ev = p.evaluate(X)
        assert np.all(ev["G"] <= 1e-9)
        assert np.allclose(ev["F"], fr.F)
        assert nondominated(fr.F, tol=0.0).size == fr.F.shape[0]
        lo, hi = p.tau_range
        if p.tau_optimised:
            assert np.all((fr.X[:, 1] >= lo - 1e-12) & (fr.X[:, 1] <= hi + 1e-12))
        else:  # hold-speed: the cell's fixed torque, applied nowhere
            assert np.all(fr.X[:, 1] == p.tau_fixed_nm)


def test_tau_at_its_exact_minimiser_beats_a_dense_grid():
    st = cell_study(random_fits(1, torque=True), *CELLS[0], points=4001)
    p = st.problem
    assert p.scaled()["two_d"]
    t = np.linspace(-1, 1, 401)
    T, S = np.meshgrid(t, t, indexing="ij")
    ev = p.evaluate(np.stack([p.to_cav(T.ravel()), p.to_tau(S.ravel())], axis=1))
    F = ev["F"][ev["G"][:, 0] <= 0]
    grid_hv = front_hypervolume(F[nondominated(F)], st.norm)
    assert st.hypervolume >= grid_hv


def test_front_is_deterministic():
    fits = random_fits(2)
    a = cell_study(fits, 9.0, 0.5 * WR, points=1001).front
    b = cell_study(fits, 9.0, 0.5 * WR, points=1001).front
    assert np.array_equal(a.F, b.F) and np.array_equal(a.X, b.X)
