"""``surrogate run``: keys follow every file a stage reads; bad options leave nothing behind."""

from __future__ import annotations

import json
import tomllib
from pathlib import Path

import pytest

from surrogate.cli import main


def _study(root: Path) -> Path:
    (root / "sim.toml").write_text("[vehicle]\nsuspension_stiffness_n_mm = 4.0\n")
    (root / "points.csv").write_text("ho_m,vc_m_s,cav_ns_mm\n0.0186,3,0.4\n")
    (root / "d.toml").write_text('[design]\nmethod = "points"\npoints = "points.csv"\n'
                                 'simulator_config = "sim.toml"\n')
    study = root / "s.toml"
    study.write_text('[study]\nrun_dir = "run"\n\n[doe]\ndesign = "d.toml"\n')
    return study


def _run(capsys, study, *extra):
    rc = main(["run", str(study), "--quiet", "--jobs", "1", *extra])
    cap = capsys.readouterr()
    actions = {}
    for line in cap.out.splitlines():
        parts = line.split()
        if len(parts) >= 2 and parts[1] in ("ran", "skipped", "disabled"):
            actions[parts[0]] = parts[1]
    return rc, actions, cap


@pytest.fixture
def study(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    return _study(tmp_path)


def test_doe_key_follows_the_points_csv_and_the_simulator_config(study, capsys):
    root = study.parent
    rc, first, _ = _run(capsys, study, "--only", "doe")
    assert rc == 0 and first == {"doe": "ran"}
    rc, again, _ = _run(capsys, study, "--only", "doe")
    assert again == {"doe": "skipped"}
    (root / "points.csv").write_text("ho_m,vc_m_s,cav_ns_mm\n0.0186,4,0.4\n")
    rc, after_points, _ = _run(capsys, study, "--only", "doe")
    assert rc == 0 and after_points == {"doe": "ran"}
    data = (root / "run" / "doe" / "dataset.csv").read_text()
    assert "\n0.0186,4.0," in data
    (root / "sim.toml").write_text("[vehicle]\nsuspension_stiffness_n_mm = 3.0\n")
    rc, after_sim, _ = _run(capsys, study, "--only", "doe")
    assert rc == 0 and after_sim == {"doe": "ran"}


def test_verify_simulates_the_vehicle_of_the_design(study, capsys):
    rc, _, _ = _run(capsys, study, "--only", "doe")
    assert rc == 0
    root = study.parent
    used = json.loads((root / "run" / "doe" / "dataset.json").read_text())
    assert used["simulator"]["config"]["vehicle"]["suspension_stiffness_n_mm"] == 4.0
    # verify is given config/simulator.toml: it must be the vehicle the DoE simulated
    cfg = tomllib.loads((root / "run" / "config" / "simulator.toml").read_text())
    assert cfg["vehicle"]["suspension_stiffness_n_mm"] == 4.0
    assert cfg == used["simulator"]["config"] or cfg["vehicle"] == \
        used["simulator"]["config"]["vehicle"]


@pytest.mark.parametrize("manifest", ["{}", "[]", '{"stages": []}', '{"stages": {"doe": 1}}',
                                      "not json"],
                         ids=["empty", "list", "stages-list", "stage-not-object", "garbage"])
def test_a_broken_manifest_reruns_instead_of_a_traceback(study, capsys, manifest):
    run = study.parent / "run"
    run.mkdir()
    (run / "manifest.json").write_text(manifest)
    rc, actions, cap = _run(capsys, study, "--only", "doe")
    assert rc == 0, cap.err
    assert actions == {"doe": "ran"}
    assert isinstance(json.loads((run / "manifest.json").read_text())["stages"], dict)


@pytest.mark.parametrize("extra, words", [
    (["--jobs", "0"], "--jobs must be a positive integer"),
    (["--jobs", "-1"], "--jobs must be a positive integer"),
    (["--scheduler", "bogus"], "--scheduler"),
    (["--only", "optimise"], "stage optimise needs"),
    (["--only", "verify"], "stage verify needs"),
], ids=["jobs-0", "jobs-negative", "scheduler-bogus", "only-optimise", "only-verify"])
def test_bad_run_options_leave_no_run_directory(study, capsys, extra, words):
    rc = main(["run", str(study), "--quiet", *extra])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and err.count("\n") == 0 and words in err, err
    assert not (study.parent / "run").exists()
