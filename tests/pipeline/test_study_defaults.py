"""One set of defaults: a study's sections are its stages' options objects, and the command
line's defaults and help come from the same declarations."""

from __future__ import annotations

import dataclasses
import re

import pytest
import tomli_w

import surrogate.stages
from surrogate.cli import build_parser
from surrogate.errors import InputError
from surrogate.optimise.config import GridConfig
from surrogate.paper import WHEEL_RADIUS_M
from surrogate.pipeline import load_study, run_pipeline
from surrogate.pipeline._stages import STAGE_NAMES, STAGES, Context
from surrogate.pipeline.study import STUDY_DEFAULTS
from surrogate.stages import DoeOptions, ExportOptions, FitOptions, VerifyOptions
from surrogate.stages.fit import FITTED_METRICS

DESIGN = {"design": {"method": "factorial"},
          "factors": {"ho_wr": [0.25], "vc_m_s": [3.0, 6.0], "cav_ns_mm": [0.4]}}

#: A value other than the default for every field of each stage's options, as a study
#: file writes it, and as the stage receives it.
SET = {
    "doe": {"jobs": (3, 3), "trial_function": ("tests.fake:row", "tests.fake:row"),
            "retry_failed": (True, True), "progress": (False, False)},
    "fit": {"seed": (7, 7), "cv_folds": (3, 3),
            "models": ({"dxw_max_m": "poly22"}, (("dxw_max_m", "poly22"),)),
            "nonnegative": (["dxw_max_m"], ("dxw_max_m",)), "robust": ("bisquare", "bisquare"),
            "normalize": (False, False), "select": (False, False), "gp": (True, True),
            "decision": (True, True)},
    "export": {"formats": (["json", "cint"], ("json", "cint")), "prefix": ("veh", "veh"),
               "target": ("host", "host")},
}
#: Fields set by a case of their own (they exclude one another).
APART = {"doe": {"scheduler": ("tcp://127.0.0.1:1", "tcp://127.0.0.1:1")}}
OPTIONS = {"doe": DoeOptions, "fit": FitOptions, "export": ExportOptions}


def _study(tmp_path, sections: dict):
    (tmp_path / "d.toml").write_text(tomli_w.dumps(DESIGN))
    data = {"study": {"run_dir": str(tmp_path / "run")}, **sections}
    data["doe"] = {"design": "d.toml", **data.get("doe", {})}
    path = tmp_path / "s.toml"
    path.write_text(tomli_w.dumps(data))
    return path


def _capture(monkeypatch, name: str) -> dict:
    seen = {}

    def stage(*args, **kwargs):
        seen.setdefault("options", [a for a in args if dataclasses.is_dataclass(a)][0])
        return None

    monkeypatch.setattr(surrogate.stages, name, stage)
    return seen


def test_every_option_of_every_stage_is_covered():
    for key, cls in OPTIONS.items():
        assert set(SET[key]) | set(APART.get(key, {})) == {f.name for f in
                                                           dataclasses.fields(cls)}, key


@pytest.mark.parametrize("case", ["together", "scheduler"])
def test_every_doe_option_reaches_the_doe_stage(tmp_path, monkeypatch, case):
    values = SET["doe"] if case == "together" else APART["doe"]
    seen = _capture(monkeypatch, "run_doe")
    study = load_study(_study(tmp_path, {"doe": {k: v for k, (v, _) in values.items()}}))
    run_pipeline(study, only="doe")
    for name, (_, expected) in values.items():
        assert getattr(seen["options"], name) == expected, name


def test_the_command_line_replaces_where_the_study_runs_its_trials(tmp_path, monkeypatch):
    seen = _capture(monkeypatch, "run_doe")
    study = load_study(_study(tmp_path, {"doe": {"jobs": 3}}))
    run_pipeline(study, only="doe", scheduler="tcp://127.0.0.1:1", quiet=True)
    opts = seen["options"]
    assert (opts.jobs, opts.scheduler, opts.progress) == (None, "tcp://127.0.0.1:1", False)


@pytest.mark.parametrize("key, function", [("fit", "fit_dataset"),
                                           ("export", "write_exports")])
def test_every_option_reaches_its_stage(tmp_path, monkeypatch, key, function):
    seen = _capture(monkeypatch, function)
    study = load_study(_study(tmp_path, {key: {k: v for k, (v, _) in SET[key].items()}}))
    STAGES[STAGE_NAMES.index(key)].run(Context(study=study, run_dir=study.run_dir))
    assert seen["options"] == OPTIONS[key](**{k: e for k, (_, e) in SET[key].items()})


def test_a_section_left_out_takes_the_stage_defaults_but_the_declared_study_ones(tmp_path):
    study = load_study(_study(tmp_path, {}))
    assert study.doe.options == DoeOptions()
    assert study.export == ExportOptions()
    assert study.fit == FitOptions(**STUDY_DEFAULTS["fit"])
    assert study.verify == VerifyOptions(**STUDY_DEFAULTS["verify"])
    assert STUDY_DEFAULTS == {"fit": {"nonnegative": ("delta_ec_j", "cdwo_s")},
                              "verify": {"sil": True}}
    assert study.fit.nonnegative != FitOptions().nonnegative
    assert study.verify.sil and not VerifyOptions().sil


def test_the_fitted_metrics_are_the_fit_s():
    from surrogate.surfaces.dataset import METRICS

    assert FITTED_METRICS == METRICS


@pytest.mark.parametrize("key, bad, message", [
    ("doe", "trial_fuction", "unknown key 'doe.trial_fuction'; did you mean "
                             "'doe.trial_function'"),
    ("doe", "bogus", r"unknown key 'doe.bogus' \(known keys: campaign, design, heldout, jobs"),
    ("fit", "cv_fold", "unknown key 'fit.cv_fold'; did you mean 'fit.cv_folds'"),
    ("fit", "bogus", "unknown key 'fit.bogus'"),
    ("export", "prefx", "unknown key 'export.prefx'; did you mean 'export.prefix'"),
], ids=["doe-close", "doe-far", "fit-close", "fit-far", "export-close"])
def test_an_unknown_key_is_refused_by_name(tmp_path, key, bad, message):
    with pytest.raises(InputError, match=message) as err:
        load_study(_study(tmp_path, {key: {bad: 1}}))
    assert str(tmp_path / "s.toml") in str(err.value) and "\n" not in str(err.value)


@pytest.mark.parametrize("key, value, message", [
    ("fit", {"nonnegative": ["bogus"]}, "fit.nonnegative must be one of"),
    ("export", {"formats": ["svg"]}, "export.formats must be one of"),
    ("doe", {"retry_failed": 1}, "doe.retry_failed must be true or false"),
], ids=["nonnegative", "format", "bool"])
def test_a_bad_option_is_refused_at_load(tmp_path, key, value, message):
    with pytest.raises(InputError, match=message):
        load_study(_study(tmp_path, {key: value}))


def _help(command: str) -> str:
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    return " ".join(sub.choices[command].format_help().split())


@pytest.mark.parametrize("command, option, cls, field", [
    ("fit", "--cv-folds CV_FOLDS", FitOptions, "cv_folds"),
    ("fit", "--seed SEED", FitOptions, "seed"),
    ("fit", "--robust {off,bisquare}", FitOptions, "robust"),
    ("export", "--prefix PREFIX", ExportOptions, "prefix"),
    ("doe", "--trial-function MODULE:NAME", DoeOptions, "trial_function"),
], ids=["cv-folds", "seed", "robust", "prefix", "trial-function"])
def test_the_help_shows_the_declared_default(command, option, cls, field):
    default = next(f.default for f in dataclasses.fields(cls) if f.name == field)
    text = _help(command)
    shown = re.search(re.escape(option) + r" .*?\(default ([^)]*)\)", text)
    assert shown and shown.group(1) == str(default)


def test_the_parsed_defaults_are_the_declared_ones():
    parser = build_parser()
    fit = parser.parse_args(["fit", "d.csv", "--out", "f.json"])
    assert (fit.seed, fit.cv_folds, fit.robust, fit.normalize, fit.select, fit.gp) == tuple(
        getattr(FitOptions(), k) for k in ("seed", "cv_folds", "robust", "normalize",
                                           "select", "gp"))
    doe = parser.parse_args(["doe", "paper", "--out", "o.csv"])
    assert (doe.jobs, doe.scheduler, doe.trial_function, doe.retry_failed) == tuple(
        getattr(DoeOptions(), k) for k in ("jobs", "scheduler", "trial_function",
                                           "retry_failed"))
    export = parser.parse_args(["export", "t.csv", "--out", "x"])
    assert export.prefix == ExportOptions().prefix


# --------------------------------------------------------------- wheel radius --

def test_the_grid_defaults_to_the_paper_s_wheel_radius():
    assert GridConfig().wheel_radius_m == WHEEL_RADIUS_M


def test_the_grid_takes_the_simulated_vehicle_s_wheel_radius(tmp_path):
    study = load_study(_study(tmp_path, {"simulator": {"vehicle": {"wheel_radius_m": 0.08}}}))
    assert study.optimise_config.grid.wheel_radius_m == 0.08


def test_the_grid_takes_the_wheel_radius_of_the_design_s_own_vehicle(tmp_path):
    (tmp_path / "sim.toml").write_text("[vehicle]\nwheel_radius_m = 0.08\n")
    design = {**DESIGN, "design": {**DESIGN["design"], "simulator_config": "sim.toml"}}
    (tmp_path / "own.toml").write_text(tomli_w.dumps(design))
    study = load_study(_study(tmp_path, {"doe": {"design": "own.toml"}}))
    assert study.optimise_config.grid.wheel_radius_m == 0.08


def test_a_grid_on_another_wheel_radius_is_refused_naming_both(tmp_path):
    sections = {"simulator": {"vehicle": {"wheel_radius_m": 0.08}},
                "optimise": {"grid": {"wheel_radius_m": 0.0745}}}
    with pytest.raises(InputError, match=r"wheel_radius_m = 0\.0745 m .* wheel radius 0\.08 m"):
        load_study(_study(tmp_path, sections))
    sections["optimise"]["grid"]["wheel_radius_m"] = 0.08
    assert load_study(_study(tmp_path, sections)).optimise_config.grid.wheel_radius_m == 0.08
