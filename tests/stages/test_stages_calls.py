"""Every stage function called directly: objects in, objects out, files where asked."""

from __future__ import annotations

import json

import numpy as np
import pytest

import surrogate
from surrogate.errors import InputError
from surrogate.optimise import OptimiseConfig, demo_fits, read_table
from surrogate.optimise.config import GridConfig
from surrogate.stages import (
    DoeOptions,
    ExportOptions,
    FitOptions,
    VerifyOptions,
    doe_command,
    fit_dataset,
    optimise_fits,
    plan_doe,
    run_doe,
    table_paths,
    validate_fits,
    validation_path,
    verify_closed_loop,
    verify_paths,
    write_exports,
    write_report,
)
from surrogate.surfaces import FitSet
from surrogate.surfaces.synthetic import synthetic_dataset
from surrogate.surfaces.validation import VALIDATION_COLUMNS

GRID = GridConfig(vc_m_s=(3.0, 9.0, 15.0), ho_pct_wr=(25.0, 50.0, 100.0))
CFG = OptimiseConfig(grid=GRID)


def fake_simulate(trial, config):
    """Deterministic stand-in of the simulator: less damping, less energy lost."""
    c, v = trial["cav_ns_mm"], trial["vc_m_s"]
    return {"status": "ok", "crossed": True, "dxw_exceeds_limit": False,
            "delta_ec_j": v * (1 + c), "pitch_rate_t2_rad_s": 0.3 * v,
            "cdwo_s": 0.02 / (1 + c), "dxw_max_m": 0.05 / (1 + c)}


@pytest.fixture(scope="module")
def data():
    return synthetic_dataset(seed=0, n_failed=2)


@pytest.fixture(scope="module")
def fitted(data, tmp_path_factory):
    out = tmp_path_factory.mktemp("fit") / "fits.json"
    return fit_dataset(data, FitOptions(select=False), out=out), out


def test_the_stage_functions_are_in_the_public_namespace():
    for name in ("run_doe", "fit_dataset", "optimise_fits", "write_exports",
                 "verify_closed_loop", "write_report", "DoeOptions", "FitOptions",
                 "ExportOptions", "VerifyOptions", "validate_fits"):
        assert getattr(surrogate, name) is getattr(surrogate.stages, name)


# ------------------------------------------------------------------- doe --

def test_run_doe_simulates_then_reuses_the_store(tmp_path):
    from surrogate.doe import full_factorial

    design = full_factorial({"ho_wr": [0.25], "vc_m_s": [6.0, 9.0], "cav_ns_mm": [1.6]})
    out = tmp_path / "d.csv"
    first = run_doe(design, out, DoeOptions(jobs=1, progress=False), command="made here")
    assert (first.n_trials, first.n_simulated, first.n_reused) == (2, 2, 0)
    assert out.is_file() and first.store.is_file()
    assert json.loads(out.with_suffix(".json").read_text())["runner"]["command"] == "made here"
    again = run_doe(design, out, DoeOptions(jobs=1, progress=False))
    assert (again.n_simulated, again.n_reused) == (0, 2)
    assert again.out.read_text() == first.out.read_text()


def test_run_doe_takes_a_named_design_with_a_config_file(tmp_path):
    cfg = tmp_path / "sim.toml"
    cfg.write_text("[vehicle]\nchassis_mass_kg = 3.5\n")
    plan = plan_doe("paper", tmp_path / "p.csv", config=cfg)
    assert plan.startswith("paper (factorial, 125 trials)")
    assert f"would write {tmp_path / 'p.csv'}" in plan and "p.sqlite" in plan
    assert not list(tmp_path.glob("p.*"))
    cfg.write_text("[vehicle]\nchassis_mass = 3.5\n")
    with pytest.raises(InputError, match=f"{cfg}: unknown key 'vehicle.chassis_mass'"):
        run_doe("paper", tmp_path / "p.csv", config=cfg)
    assert not list(tmp_path.glob("p.*"))


def test_run_doe_refuses_a_config_beside_a_design_object(tmp_path):
    from surrogate.doe import paper_design

    with pytest.raises(InputError, match="a Design carries its own"):
        run_doe(paper_design(), tmp_path / "p.csv", config=tmp_path / "sim.toml")
    assert not list(tmp_path.iterdir())


def test_doe_command_leaves_out_what_does_not_change_the_data():
    opts = DoeOptions(jobs=4, scheduler="tcp://h:1", trial_function="m:f")
    assert doe_command("d.toml", "o.csv", opts, store="s.sqlite") == (
        "surrogate doe d.toml --out o.csv --store s.sqlite --scheduler tcp://h:1 "
        "--trial-function m:f")


def test_doe_options_from_a_mapping_name_a_bad_key():
    assert DoeOptions.from_dict({"jobs": 2}).jobs == 2
    with pytest.raises(InputError, match="unknown key 'job'; did you mean 'jobs'"):
        DoeOptions.from_dict({"job": 2})


# ------------------------------------------------------------------- fit --

def test_fit_dataset_returns_the_fitset_and_writes_it(fitted, data):
    fs, out = fitted
    assert isinstance(fs, FitSet)
    assert FitSet.from_json(out).digest() == fs.digest()
    assert fs.info["source"]["n_excluded"] == 2


def test_fit_dataset_options_reach_the_fit(data, tmp_path):
    opts = FitOptions(seed=3, cv_folds=4, models={"dxw_max_m": "poly22"},
                      nonnegative=("cdwo_s", "cdwo_s"), select=False)
    assert opts.models == (("dxw_max_m", "poly22"),) and opts.nonnegative == ("cdwo_s",)
    fs = fit_dataset(data, opts, figures=tmp_path / "figs")
    assert fs.info["settings"]["seed"] == 3 and fs.info["settings"]["cv_folds"] == 4
    assert {f.model for f in fs.entries if f.metric == "dxw_max_m"} == {"poly22"}
    assert fs.info["settings"]["nonnegative"] == ["cdwo_s"]
    from surrogate.surfaces.plots import figure_paths

    written = figure_paths(fs, tmp_path / "figs")
    assert written[-2:] == [tmp_path / "figs" / "parity.png", tmp_path / "figs" / "residuals.png"]
    assert all(p.is_file() for p in written)
    assert sorted(p.name for p in (tmp_path / "figs").iterdir()) == sorted(p.name for p in written)


def test_fit_dataset_reads_a_csv_and_validates_on_heldout_trials(data, tmp_path):
    csv = tmp_path / "data.csv"
    data.to_csv(csv, index=False)
    held = synthetic_dataset(seed=5, ho_levels_m=(0.03, 0.05))
    out = tmp_path / "fits.json"
    fs = fit_dataset(csv, FitOptions(select=False), out=out, heldout=held)
    table = (tmp_path / "fits.validation.csv").read_text().splitlines()
    assert table[0] == ",".join(VALIDATION_COLUMNS)
    again, counts = validate_fits(out, held)
    assert counts["n_rows"] == len(held)
    assert again.to_csv(index=False, float_format="%.10g").splitlines() == table
    assert fs.digest() == FitSet.from_json(out).digest()


@pytest.mark.parametrize("kwargs, match", [
    ({"cv_folds": 1}, r"cv_folds must be in \[2, inf\], got 1"),
    ({"seed": -1}, r"seed must be in \[0, inf\], got -1"),
    ({"robust": "huber"}, "robust must be one of off, bisquare, got 'huber'"),
], ids=["folds", "seed", "robust"])
def test_fit_options_refuse_bad_values_in_one_line(kwargs, match):
    with pytest.raises(InputError, match=match) as err:
        FitOptions(**kwargs)
    assert "\n" not in str(err.value)


def test_fit_dataset_bad_model_writes_nothing(data, tmp_path):
    out = tmp_path / "fits.json"
    with pytest.raises(InputError, match="poly77"):
        fit_dataset(data, FitOptions(models={"cdwo_s": "poly77"}), out=out)
    assert not list(tmp_path.iterdir())


def test_validation_path():
    assert validation_path("a/F.json").name == "F.validation.csv"


# -------------------------------------------------------------- optimise --

def test_optimise_fits_from_the_object_and_from_its_file_agree(fitted, tmp_path):
    fs, out = fitted
    cfg = OptimiseConfig(grid=GridConfig(vc_m_s=(4.0, 10.0, 14.0), ho_pct_wr=(30.0, 60.0)))
    in_memory = optimise_fits(fs, cfg, out=tmp_path / "a.csv")
    from_file = optimise_fits(out, cfg, out=tmp_path / "b.csv")
    assert in_memory.csv_text() == from_file.csv_text()
    assert (tmp_path / "a.csv").read_text() == (tmp_path / "b.csv").read_text()
    assert in_memory.grid("cav_ns_mm").shape == (3, 2)


def test_optimise_fits_writes_the_table_and_its_sidecar(tmp_path):
    table = optimise_fits(demo_fits(), CFG, out=tmp_path / "t.csv")
    csv, meta = table_paths(tmp_path / "t.csv")
    assert (csv, meta) == table.to_csv(tmp_path / "t.csv")
    assert read_table(csv).csv_text() == table.csv_text()
    assert json.loads(meta.read_text())["config"]["grid"]["vc_m_s"] == [3.0, 9.0, 15.0]


@pytest.mark.parametrize("out, match", [("t.txt", "--out must name a .csv file"),
                                        ("no/t.csv", "does not exist; create it first")])
def test_optimise_fits_checks_the_output_first(tmp_path, out, match):
    with pytest.raises(InputError, match=match):
        optimise_fits(tmp_path / "missing.json", CFG, out=tmp_path / out)


# ---------------------------------------------------------------- export --

@pytest.fixture(scope="module")
def table():
    return optimise_fits(demo_fits(), CFG)


def test_write_exports_from_the_object_and_from_its_file_agree(table, tmp_path):
    path, _ = table.to_csv(tmp_path / "t.csv")
    a = write_exports(table, tmp_path / "a", ExportOptions(formats=("json", "c"), prefix="x"))
    b = write_exports(path, tmp_path / "b", ExportOptions(formats=("json", "c"), prefix="x"))
    assert [p.name for p in a] == ["crossing_table.json", "x_table.h", "x_table.c"]
    assert [p.read_bytes() for p in a] == [p.read_bytes() for p in b]


def test_write_exports_defaults_to_every_format(table, tmp_path):
    names = {p.suffix for p in write_exports(table, tmp_path)}
    assert names == {".csv", ".json", ".h", ".c", ".dcm"}


def test_write_exports_bad_format_writes_nothing(table, tmp_path):
    with pytest.raises(InputError, match="formats must be one of .*, got .xml."):
        write_exports(table, tmp_path / "o", ExportOptions(formats=("xml",)))
    assert not (tmp_path / "o").exists()


# ---------------------------------------------------------------- verify --

def test_verify_closed_loop_writes_points_and_summary(table, tmp_path):
    out = tmp_path / "v.csv"
    report = verify_closed_loop(table, VerifyOptions(points=5, seed=2), fits=demo_fits(),
                                out=out, simulate=fake_simulate)
    assert len(report.points) == 5 and report.summary["seed"] == 2
    points, summary = verify_paths(out)
    assert points.read_text().count("\n") == 6
    assert json.loads(summary.read_text()) == json.loads(json.dumps(report.summary))
    again = verify_closed_loop(table, VerifyOptions(points=5, seed=2), fits=demo_fits(),
                               simulate=fake_simulate)
    assert np.array_equal(again.points["vc_m_s"], report.points["vc_m_s"])


def test_verify_closed_loop_reads_files(tmp_path):
    table = optimise_fits(demo_fits(torque_factor=True), CFG)  # a τ to clip
    path, _ = table.to_csv(tmp_path / "t.csv")
    fits = tmp_path / "fits.json"
    demo_fits().to_json(fits)
    sim = tmp_path / "sim.toml"
    sim.write_text("[drive]\nmotor_torque_limit_nm = 1.5\n")
    report = verify_closed_loop(path, VerifyOptions(points=3), fits=fits, sim_config=sim,
                                simulate=fake_simulate)
    assert report.summary["prediction_source"] == "fits"
    assert (report.points["tau_nm"].abs() <= 1.5).all()


@pytest.mark.parametrize("kwargs, match", [({"points": 0}, "--points must be at least 1"),
                                           ({"seed": -2}, r"seed must be in \[0, inf\]")])
def test_verify_closed_loop_bad_options(table, kwargs, match):
    with pytest.raises(InputError, match=match):
        verify_closed_loop(table, VerifyOptions(**kwargs), simulate=fake_simulate)


# ---------------------------------------------------------------- report --

def test_write_report_from_a_run_directory(data, table, tmp_path):
    from surrogate.pipeline import load_study

    study_file = tmp_path / "s.toml"
    study_file.write_text('[study]\nname = "direct"\nrun_dir = "run"\n'
                          '[verify]\npoints = 2\n'
                          '[report]\ntrial_vc_m_s = 6.0\ntrial_cav_ns_mm = [1.6]\n')
    study = load_study(study_file)
    run = tmp_path / "run"
    (run / "doe").mkdir(parents=True)
    data.to_csv(run / "doe" / "dataset.csv", index=False)
    for folder in ("fit", "optimise", "verify"):
        (run / folder).mkdir()
    fit_dataset(data, FitOptions(select=False), out=run / "fit" / "fits.json")
    table.to_csv(run / "optimise" / "table.csv")
    verify_closed_loop(table, VerifyOptions(points=2), out=run / "verify" / "verify.csv",
                       simulate=fake_simulate)
    path = write_report(study, run)
    assert path == run / "report.html"
    html = path.read_text()
    for section in ("Study direct", "Figures 5–8", "trends", "Coefficients",
                    "The optimal table", "Closed-loop verification"):
        assert section in html
    assert (run / "report" / "trials.png").is_file()
