"""The quick study end to end: a clean run, a no-change rerun, a weight change."""

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


def _run(study, cwd, *extra):
    proc = subprocess.run([sys.executable, "-m", "surrogate", "run", str(study), "--quiet",
                           *extra], cwd=cwd, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr[-3000:]
    actions = {}
    for line in proc.stdout.splitlines():
        parts = line.split()
        if parts[:2] in (["flight", "disabled"], ["refine", "disabled"]):
            continue  # the quick study runs no flight law and no refinement
        if len(parts) >= 2 and parts[1] in ("ran", "skipped", "disabled"):
            actions[parts[0]] = parts[1]
    return actions, proc.stdout


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    root = tmp_path_factory.mktemp("quick")
    studies = root / "studies"
    shutil.copytree(REPO / "studies", studies)
    study = studies / "quick.toml"
    first, _ = _run(study, root)
    return root, study, first


def test_clean_run_runs_every_stage(quick):
    root, _, first = quick
    assert first == dict.fromkeys(
        ("doe", "fit", "optimise", "export", "verify", "report"), "ran")
    run = root / "runs" / "quick"
    manifest = json.loads((run / "manifest.json").read_text())
    assert set(manifest["stages"]) == set(first)
    for stage in manifest["stages"].values():
        assert stage["input_key"] and stage["outputs"] and stage["seconds"] >= 0
    for f in ("doe/dataset.csv", "fit/fits.json", "optimise/table.csv", "verify/verify.csv",
              "report.html", "config/study.toml", "config/simulator.toml"):
        assert (run / f).is_file(), f
    assert any((run / "export").rglob("*.h"))
    report = (run / "report.html").read_text()
    for section in ("Figures 5–8", "trends", "Figure 9", "Coefficients", "The optimal table",
                    "Closed-loop verification"):
        assert section in report


def test_rerun_with_nothing_changed_does_nothing(quick):
    root, study, _ = quick
    again, out = _run(study, root)
    assert set(again.values()) == {"skipped"}
    assert "nothing to do" in out


def test_a_temporary_left_by_a_killed_export_is_not_an_output(quick):
    root, study, _ = quick
    stray = root / "runs" / "quick" / "export" / ".crossing_table.h.k1ll3d.tmp"
    stray.write_text("half a header")
    again, _ = _run(study, root)
    assert set(again.values()) == {"skipped"}
    manifest = json.loads((root / "runs" / "quick" / "manifest.json").read_text())
    assert not any(".tmp" in k for k in manifest["stages"]["export"]["outputs"])
    stray.unlink()


def test_weight_change_reruns_optimise_and_later_only(quick):
    root, study, _ = quick
    text = study.read_text()
    study.write_text(text.replace("[export]", "[optimise.method]\nweights = [1.0, 2.0, 0.5]\n\n"
                                  "[export]"))
    changed, _ = _run(study, root)
    assert changed == {"doe": "skipped", "fit": "skipped", "optimise": "ran", "export": "ran",
                       "verify": "ran", "report": "ran"}
    resolved = (root / "runs" / "quick" / "config" / "optimise.toml").read_text()
    assert "2.0" in resolved


def test_bad_study_fails_in_one_line_and_writes_nothing(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('[study]\nrun_dir = "out"\n\n[optimise.method]\nweigths = [1, 1, 1]\n')
    proc = subprocess.run([sys.executable, "-m", "surrogate", "run", str(bad)], cwd=tmp_path,
                          capture_output=True, text=True)
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and "method.weigths" in proc.stderr
    assert "method.weights" in proc.stderr and str(bad) in proc.stderr
    assert not (tmp_path / "out").exists()
