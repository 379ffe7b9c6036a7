"""The MATLAB export reproduces the lookup and the fitted surfaces in GNU Octave."""

import subprocess

import numpy as np
import pytest
from conftest import require_tool
from scipy.io import loadmat, savemat

from surrogate.errors import InputError
from surrogate.export import export_table, lookup
from surrogate.export.matlab import mat_bytes, surface_function
from surrogate.optimise import PolynomialFits, demo_fits


def _tau_fits():
    """Fits whose pitch model depends on tau, with powers of all three variables."""
    lv = [0.02, 0.05, 0.07]
    rng = np.random.default_rng(3)
    exps2 = [[0, 0], [1, 0], [0, 1], [2, 0], [1, 1]]
    exps3 = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 1], [0, 2, 1], [0, 0, 2]]
    models = {m: {"variables": ["vc_m_s", "cav_ns_mm"], "exponents": exps2,
                  "coef": rng.normal(size=(3, 5)).tolist()}
              for m in ("delta_ec_j", "cdwo_s", "dxw_max_m")}
    models["pitch_rate_t2_rad_s@tau"] = {"variables": ["vc_m_s", "cav_ns_mm", "tau_nm"],
                                         "exponents": exps3,
                                         "coef": rng.normal(size=(3, 7)).tolist()}
    box = {"vc_m_s": (3.0, 15.0), "cav_ns_mm": (0.4, 6.4), "tau_nm": (0.0, 1.0)}
    return PolynomialFits(lv, models, 0.04, box)


def _octave(cwd, script):
    octave = require_tool("octave-cli")
    r = subprocess.run([octave, "--norc", "--quiet", "--eval", script], cwd=cwd,
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr + r.stdout
    return r


def test_mat_holds_the_table_and_is_deterministic(paper_table, tmp_path):
    export_table(paper_table, tmp_path, ["mat"])
    m = loadmat(tmp_path / "crossing_table.mat", squeeze_me=True)
    t = paper_table
    assert np.array_equal(m["vc_bp_m_s"], t.vc_m_s) and np.array_equal(m["ho_bp_m"], t.ho_m)
    assert np.array_equal(m["cav_ns_mm"], t.grid("cav_ns_mm").astype(float))
    assert np.array_equal(m["feasible"].astype(bool), t.grid("feasible").astype(bool))
    assert m["cav_fallback_ns_mm"] == t.meta["fallback"]["cav_ns_mm"]
    assert str(m["meta"]["units"].item()["cav_ns_mm"]) == "N s/mm"
    assert mat_bytes(t) == (tmp_path / "crossing_table.mat").read_bytes()


def test_octave_reproduces_the_lookup(paper_table, tmp_path):
    t = paper_table
    export_table(t, tmp_path, ["mat"])
    rng = np.random.default_rng(5)
    n = 1000
    vc = rng.uniform(t.vc_m_s[0] - 2, t.vc_m_s[-1] + 2, n)
    ho = rng.uniform(t.ho_m[0] - 0.01, t.ho_m[-1] + 0.01, n)
    vc[:100] = rng.choice(t.vc_m_s, 100)  # on the breakpoints
    vc[100:103] = [np.nan, np.inf, -np.inf]
    ho[103:106] = [np.nan, np.inf, -np.inf]
    savemat(tmp_path / "pts.mat", {"vc": vc[:, None], "ho": ho[:, None]})
    _octave(tmp_path, "S = load('crossing_table.mat'); P = load('pts.mat'); "
            "crossing_table_lut; [cav, tau] = crossing_lookup(S, P.vc, P.ho); "
            "blk = crossing_cav_block.Table; bp1 = crossing_cav_block.BreakpointsForDimension1; "
            "bp2 = crossing_tau_block.BreakpointsForDimension2; "
            "save('-v6', 'out.mat', 'cav', 'tau', 'blk', 'bp1', 'bp2');")
    o = loadmat(tmp_path / "out.mat", squeeze_me=True)
    fb = t.meta["fallback"]
    for key, col, f in (("cav", "cav_ns_mm", fb["cav_ns_mm"]), ("tau", "tau_nm", fb["tau_nm"])):
        z = t.grid(col).astype(float)
        ref = lookup(z, t.vc_m_s, t.ho_m, vc, ho, f)
        assert o[key].shape == (n,)
        assert np.max(np.abs(o[key] - ref)) <= 1e-6 * max(1.0, np.abs(z).max()), key
    bad = ~(np.isfinite(vc) & np.isfinite(ho))
    assert bad.sum() == 6 and np.all(o["cav"][bad] == fb["cav_ns_mm"])
    assert np.array_equal(o["blk"], t.grid("cav_ns_mm").astype(float))
    assert np.array_equal(o["bp1"], t.vc_m_s) and np.array_equal(o["bp2"], t.ho_m)


@pytest.mark.parametrize("which", ["paper", "tau"])
def test_octave_surface_functions_equal_the_predictions(paper_table, tmp_path, which):
    fits = demo_fits() if which == "paper" else _tau_fits()
    export_table(paper_table, tmp_path, ["mat"], fits=fits)
    lv = fits.ho_levels_m
    hs = [lv[0], 0.5 * (lv[0] + lv[1]), lv[1], 0.3 * lv[-2] + 0.7 * lv[-1], lv[-1]]
    rng = np.random.default_rng(7)
    n = 200
    vc = rng.uniform(3, 15, n)
    cav = rng.uniform(0.4, 6.4, n)
    tau = rng.uniform(0.0, 1.0, n)
    ho = np.repeat(hs, n // len(hs))
    savemat(tmp_path / "pts.mat", {"vc": vc[:, None], "cav": cav[:, None], "tau": tau[:, None],
                                   "ho": ho[:, None]})
    names = {m: surface_function(fits, m)[0][:-2] for m in fits.metrics}
    calls = []
    for m, fn in names.items():
        extra = ", P.tau" if "tau_nm" in fits.variables(m) else ""
        calls.append(f"{fn} = {fn}(P.vc, P.cav, P.ho{extra});")
    _octave(tmp_path, "P = load('pts.mat'); " + " ".join(calls)
            + f" save('-v6', 'out.mat', {', '.join(repr(v) for v in names.values())});")
    o = loadmat(tmp_path / "out.mat", squeeze_me=True)
    for m, fn in names.items():
        cols = {"vc_m_s": vc, "cav_ns_mm": cav, "tau_nm": tau}
        X = np.stack([cols[v] for v in fits.variables(m)], axis=1)
        ref = np.empty(n)
        for h in hs:
            k = ho == h
            ref[k] = fits.predict(m, h, X[k])
        scale = max(1.0, np.abs(ref).max())
        assert np.max(np.abs(o[fn] - ref)) <= 1e-9 * scale, m
    text = (tmp_path / "crossing_delta_ec_j.m").read_text()
    assert "e00" in text and ("e11" in text if which == "paper" else True)
    if which == "tau":
        assert "p111" in (tmp_path / "crossing_pitch_rate_t2_rad_s_tau.m").read_text()


def test_octave_refuses_a_height_outside_the_fits(paper_table, tmp_path):
    export_table(paper_table, tmp_path, ["mat"], fits=demo_fits())
    octave = require_tool("octave-cli")
    r = subprocess.run([octave, "--norc", "--quiet", "--eval",
                        "crossing_cdwo_s(9, 1, 0.5)"], cwd=tmp_path, capture_output=True,
                       text=True, timeout=300)
    assert r.returncode != 0 and "fitted heights" in r.stderr


def test_bad_prefix_is_refused(paper_table, tmp_path):
    with pytest.raises(InputError, match="prefix"):
        export_table(paper_table, tmp_path / "x", ["mat"], prefix="1x")
    assert not (tmp_path / "x").exists()


def test_export_cli_writes_the_matlab_files(paper_table, tmp_path, capsys):
    from surrogate.cli import main

    paper_table.to_csv(tmp_path / "t.csv")
    demo_fits().to_json(tmp_path / "fits.json")
    assert main(["export", str(tmp_path / "t.csv"), "--format", "mat,cint", "--fits",
                 str(tmp_path / "fits.json"), "--out", str(tmp_path / "o")]) == 0
    names = sorted(p.name for p in (tmp_path / "o").iterdir())
    assert names == sorted(["crossing_table.mat", "crossing_table_lut.m", "crossing_lookup.m",
                            "crossing_delta_ec_j.m", "crossing_pitch_rate_t2_rad_s.m",
                            "crossing_cdwo_s.m", "crossing_dxw_max_m.m",
                            "crossing_table_int.h", "crossing_table_int.c"])
    assert main(["export", str(tmp_path / "t.csv"), "--format", "mat", "--fits",
                 str(tmp_path / "missing.json"), "--out", str(tmp_path / "p")]) == 2
    err = capsys.readouterr().err.strip()
    assert "missing.json" in err and len(err.splitlines()) == 1
    assert not (tmp_path / "p").exists()
