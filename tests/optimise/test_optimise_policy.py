"""The main job's table: a torque policy per cell chosen by the optimiser, safe by the
classifiers, exported to C that agrees with the Python lookup."""

import shutil
import subprocess
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from surrogate.crossing_table import policy_fallback
from surrogate.export import export_table, lookup, lookup_policy, policy_codes
from surrogate.optimise import OptimiseConfig, optimise_table
from surrogate.pipeline.study import load_study
from surrogate.surfaces import FitSet
from surrogate.surfaces.outcomes import OUTCOMES

ROOT = Path(__file__).resolve().parents[2]
FLAGS = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic"]


@pytest.fixture(scope="module")
def main_fits():
    """The main job's fits: Table 1 and the torque campaign, with its fit options."""
    study = load_study(ROOT / "studies/paper.toml")
    df = pd.concat([pd.read_csv(ROOT / "data/paper.csv"),
                    pd.read_csv(ROOT / "data/torque_campaign.csv")], ignore_index=True)
    return FitSet.fit_dataset(df, seed=study.fit.seed, cv_folds=study.fit.cv_folds,
                              nonnegative=study.fit.nonnegative)


@pytest.fixture(scope="module")
def main_config():
    study = load_study(ROOT / "studies/paper.toml")
    return OptimiseConfig.from_dict(study.optimise)


@pytest.fixture(scope="module")
def main_table(main_fits, main_config):
    return optimise_table(main_fits, main_config)


def _admissible(fits, cfg, h, X, policy):
    from surrogate.optimise.problem import grip_model, grip_torque_limit

    suffix = "@tau" if policy == "constant" else ""
    _, hi = fits.predict_interval("dxw_max_m" + suffix, h, X)
    ok = ((hi <= fits.dxw_limit_m)
          & (fits.probability("crossed", policy, h, X) >= cfg.constraint.p_cross_min)
          & (fits.probability("tipped_over", policy, h, X) <= cfg.constraint.p_tip_max))
    grip = grip_model(fits, cfg.constraint)
    if policy == "constant" and grip is not None:  # a constant torque keeps grip up to it
        lo, top = fits.design_box["tau_nm"]
        lo, top = max(0.0, lo), min(cfg.torque.motor_limit_nm, top)
        tau_grip = grip_torque_limit(lambda Y: grip(h, Y), X[:, 0], X[:, 1], lo, top,
                                     cfg.constraint.p_grip_saturated_max)
        ok &= ~np.isnan(tau_grip) & (X[:, 2] <= np.nan_to_num(tau_grip, nan=-np.inf))
    return ok


def test_every_metric_and_outcome_depends_on_tau(main_fits):
    for m in ("delta_ec_j", "pitch_rate_t2_rad_s", "cdwo_s", "dxw_max_m", "landing_pitch_deg"):
        assert main_fits.variables(m + "@tau") == ("vc_m_s", "cav_ns_mm", "tau_nm")
        X = np.array([[9.0, 1.6, 0.1], [9.0, 1.6, 1.1]])
        assert np.ptp(main_fits.predict(m + "@tau", main_fits.ho_levels_m[1], X)) > 0, m
    for oc in ("crossed", "tipped_over"):
        assert main_fits.has_outcome(oc, "constant") and main_fits.has_outcome(oc, "hold-speed")


def test_classifiers_are_calibrated_out_of_fold(main_fits):
    t = main_fits.outcome_table()
    t = t[t.outcome.isin(OUTCOMES)]  # the grip classifiers, when the data has them, aside
    assert len(t) == 20  # 2 outcomes x 2 policies x 5 heights
    fitted = t[t.kind == "logistic"]
    assert len(fitted) >= 10
    base = (fitted.n_positive / fitted.n) * (1 - fitted.n_positive / fitted.n)
    # every classifier beats the uninformative 0.5 (Brier 0.25); on average they beat the
    # base rate of their own height
    assert (fitted.cv_brier < 0.25).all(), fitted
    assert fitted.cv_brier.mean() < base.mean()
    assert np.isfinite(t.cv_log_loss).all()


def test_every_feasible_cell_has_an_optimised_policy(main_table, main_fits, main_config):
    f = main_table.frame
    feas = f[f.feasible]
    assert len(feas) > 0.3 * len(f)
    assert set(feas.torque_policy) == {"constant", "hold-speed"}  # both chosen somewhere
    assert (feas.tau_source == "optimised").all()
    # the chosen point satisfies every constraint, recomputed from the fits
    for _, r in feas.iterrows():
        pol = r.torque_policy
        X = np.array([[r.vc_m_s, r.cav_ns_mm] + ([r.tau_nm] if pol == "constant" else [])])
        assert _admissible(main_fits, main_config, r.ho_m, X, pol)[0], r.to_dict()
    # no tau by rule: tau varies over the constant cells, not one value per height
    const = feas[feas.torque_policy == "constant"]
    assert const.groupby("ho_m").tau_nm.nunique().max() > 1


def test_policy_choice_is_optimal_against_random_settings(main_fits, main_config):
    """With |pitch rate| alone as objective no admissible random setting of either policy
    beats the table's (up to the search grid), once every predicted gain is taken. The pitch
    rate is the one the optimiser minimises (the ballistic one when the fits have it)."""
    from surrogate._typedconfig import replace
    from surrogate.optimise.policy import pitch_metric

    pm = pitch_metric(main_fits)

    cfg = replace(main_config, method=replace(main_config.method, weights=(0.0, 1.0, 0.0)),
                  grid=replace(main_config.grid, vc_m_s=(4.0, 8.0, 12.0),
                               ho_pct_wr=(25.0, 50.0, 80.0)),
                  constraint=replace(main_config.constraint, improvement_level=0.5))
    table = optimise_table(main_fits, cfg)
    rng = np.random.default_rng(0)
    n_checked = 0
    for _, r in table.frame[table.frame.feasible].iterrows():
        best = abs(r[pm])
        A = rng.uniform(0.4, 6.4, 400)
        T = rng.uniform(0.0, main_fits.design_box["tau_nm"][1], 400)
        for pol, X in (("constant", np.column_stack([np.full(400, r.vc_m_s), A, T])),
                       ("hold-speed", np.column_stack([np.full(400, r.vc_m_s), A]))):
            ok = _admissible(main_fits, cfg, r.ho_m, X, pol)
            if ok.any():
                suffix = "@tau" if pol == "constant" else ""
                p = np.abs(main_fits.predict(pm + suffix, r.ho_m, X[ok]))
                assert p.min() >= best - 0.05 * max(best, 1.0), (r.to_dict(), pol, p.min())
                n_checked += 1
    assert n_checked >= 5


def test_a_cell_leaves_the_baseline_only_for_a_significant_gain(main_fits, main_config):
    """Cells that keep the baseline (maximum damping, hold-speed) say so; the others'
    predicted gain over the baseline exceeds its prediction-error bound; a stricter
    level keeps more cells at the baseline."""
    from surrogate._typedconfig import replace

    def table_at(level):
        return optimise_table(main_fits, replace(main_config, constraint=replace(
            main_config.constraint, improvement_level=level)))

    loose, default, strict = table_at(0.5), table_at(0.95), table_at(0.999)
    kept = [t.frame.binding.str.contains("baseline").sum() for t in (loose, default, strict)]
    assert kept[0] == 0 and kept[0] <= kept[1] <= kept[2] and kept[2] > 0, kept
    f = default.frame
    cav_max = main_config.damper.cav_max_ns_mm
    base = f[f.binding.str.contains("baseline")]
    assert (base.torque_policy == "hold-speed").all() and np.allclose(base.cav_ns_mm, cav_max)
    # the per-cell normalisation is in the meta, in the table's row order
    norm = default.meta["normalisation"]
    assert len(norm["lo"]) == len(f) and (np.array(norm["hi"]) >= np.array(norm["lo"])).all()


def test_crossing_constraint_binds(main_fits, main_config):
    from surrogate._typedconfig import replace

    grid = replace(main_config.grid, vc_m_s=(3.0, 6.0, 9.0, 12.0, 15.0))
    loose = optimise_table(main_fits, replace(main_config, grid=grid, constraint=replace(
        main_config.constraint, p_cross_min=0.0, p_tip_max=1.0)))
    strict = optimise_table(main_fits, replace(main_config, grid=grid, constraint=replace(
        main_config.constraint, p_cross_min=0.95, p_tip_max=1.0)))
    # without the constraint some chosen settings are predicted not to cross; with it none
    assert (loose.frame.p_cross < 0.95).any()
    s = strict.frame[strict.frame.feasible]
    assert (s.p_cross >= 0.95).all()
    assert s.binding.str.contains("p_cross").any() or (~strict.frame.feasible).sum() > (
        ~loose.frame.feasible).sum()
    tip = optimise_table(main_fits, replace(main_config, grid=grid, constraint=replace(
        main_config.constraint, p_tip_max=0.05)))
    t = tip.frame[tip.frame.feasible]
    assert (t.p_tip <= 0.05).all() and tip.frame.feasible.sum() < strict.frame.feasible.sum()


def test_infeasible_cells_get_the_documented_fallback(main_table, main_config):
    f = main_table.frame[~main_table.frame.feasible]
    assert len(f) > 0
    assert (f.torque_policy == "hold-speed").all()
    assert np.allclose(f.cav_ns_mm, main_config.damper.cav_max_ns_mm)
    assert np.allclose(f.tau_nm, main_config.fallback.nonfinite_tau_nm)
    assert main_table.meta["fallback"]["torque_policy"] == "hold-speed"
    assert (f.score == -1.0).all()
    assert (main_table.frame[main_table.frame.feasible].score >= 0).all()


def test_hold_speed_cells_carry_their_constant_neighbours_torque(main_table):
    """Next to a constant-torque cell, a feasible hold-speed cell holds that neighbour's τ,
    so that the bilinear τ lookup does not blend in a torque no cell chose."""
    f = main_table.frame
    vc, ho = list(main_table.vc_m_s), list(main_table.ho_m)
    at = {(r.vc_m_s, r.ho_m): r for r in f.itertuples()}
    n_checked = 0
    for r in f[(f.torque_policy == "hold-speed") & f.feasible].itertuples():
        i, j = vc.index(r.vc_m_s), ho.index(r.ho_m)
        near = [at[(vc[i + di], ho[j + dj])] for di, dj in ((-1, 0), (1, 0), (0, -1), (0, 1))
                if 0 <= i + di < len(vc) and 0 <= j + dj < len(ho)]
        taus = [n.tau_nm for n in near if n.torque_policy == "constant"]
        if taus:
            assert r.tau_nm == max(taus), (r, taus)
            n_checked += 1
    assert n_checked > 0


def test_table_csv_round_trips_the_policy(main_table, tmp_path):
    from surrogate.optimise import read_table

    main_table.to_csv(tmp_path / "t.csv")
    back = read_table(tmp_path / "t.csv")
    assert (back.frame.torque_policy == main_table.frame.torque_policy).all()
    np.testing.assert_array_equal(policy_codes(back), policy_codes(main_table))


HARNESS = r"""
#include <stdio.h>
#include "crossing_table.h"
int main(void)
{
    double in[2];
    while (fread(in, sizeof(double), 2, stdin) == 2) {
        float v = (float)in[0];
        float h = (float)in[1];
        double out[3];
        out[0] = (double)crossing_policy(v, h);
        out[1] = (double)crossing_cav(v, h);
        out[2] = (double)crossing_tau(v, h);
        if (fwrite(out, sizeof(double), 3, stdout) != 3) {
            return 1;
        }
    }
    return 0;
}
"""


@pytest.mark.skipif(shutil.which("gcc") is None, reason="gcc not installed")
def test_c_policy_agrees_with_the_python_lookup(main_table, tmp_path):
    t = main_table
    export_table(t, tmp_path, ["c"])
    (tmp_path / "harness.c").write_text(HARNESS)
    exe = tmp_path / "harness"
    r = subprocess.run(["gcc", *FLAGS, "-O2", "-I", str(tmp_path), str(tmp_path / "harness.c"),
                        str(tmp_path / "crossing_table.c"), "-lm", "-o", str(exe)],
                       capture_output=True, text=True)
    assert r.returncode == 0 and r.stderr == "", r.stderr
    rng = np.random.default_rng(5)
    n = 20000
    vc = rng.uniform(t.vc_m_s[0] - 2, t.vc_m_s[-1] + 2, n)
    ho = rng.uniform(t.ho_m[0] - 0.01, t.ho_m[-1] + 0.01, n)
    vc[:500] = rng.choice(t.vc_m_s, 500)  # on breakpoints and exact midpoints
    mid = 0.5 * (t.ho_m[:-1] + t.ho_m[1:])
    ho[500:1000] = rng.choice(mid, 500)
    vc[1000:1010], ho[1010:1020] = np.nan, np.inf
    data = np.column_stack([vc, ho]).astype(np.float64).tobytes()
    out = subprocess.run([str(exe)], input=data, capture_output=True, check=True).stdout
    out = np.frombuffer(out, dtype=np.float64).reshape(-1, 3)
    codes = policy_codes(t)
    ref = lookup_policy(codes, t.vc_m_s, t.ho_m, vc, ho, policy_fallback(t))
    np.testing.assert_array_equal(out[:, 0].astype(int), ref)
    assert set(np.unique(ref)) == {0, 1}
    assert np.all(ref[1000:1020] == 0)  # non-finite input: the hold-speed fallback
    v32, h32 = vc.astype(np.float32).astype(float), ho.astype(np.float32).astype(float)
    fb = t.meta["fallback"]
    for k, col, f in ((1, "cav_ns_mm", fb["cav_ns_mm"]), (2, "tau_nm", fb["tau_nm"])):
        z = t.grid(col).astype(float)
        want = lookup(z, t.vc_m_s, t.ho_m, v32, h32, f)
        assert np.max(np.abs(out[:, k] - want)) <= 1e-5 * max(1.0, np.abs(z).max())
    # at a breakpoint the policy is the cell's own
    i, j = 3, 7
    assert lookup_policy(codes, t.vc_m_s, t.ho_m, t.vc_m_s[i], t.ho_m[j], 0) == codes[i, j]


def test_exports_carry_the_policy(main_table, tmp_path):
    import json

    export_table(main_table, tmp_path, ["csv", "json", "dcm"])
    codes = policy_codes(main_table)
    rows = (tmp_path / "crossing_policy.csv").read_text().strip().splitlines()
    got = np.array([[int(x) for x in r.split(",")[1:]] for r in rows[1:]])
    np.testing.assert_array_equal(got, codes)
    doc = json.loads((tmp_path / "crossing_table.json").read_text())
    tp = doc["torque_policy"]
    assert tp["encoding"] == {"constant": 1, "hold-speed": 0} and tp["fallback"] == "hold-speed"
    assert np.array_equal(np.vectorize(tp["encoding"].get)(np.array(tp["values"])), codes)
    dcm = (tmp_path / "crossing_table.dcm").read_text()
    assert "KENNFELD crossing_policy 25 16" in dcm and "FESTWERT crossing_policy_fallback" in dcm
