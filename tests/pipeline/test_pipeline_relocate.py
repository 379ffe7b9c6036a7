"""A finished run stays up to date when it moves: the run directory copied elsewhere,
or the whole checkout moved; and a no-change rerun imports no numerical library."""

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
STAGES = ("doe", "fit", "optimise", "export", "verify", "report")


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
    return actions


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """The quick study run once in a checkout-like tree: studies/ and runs/ side by side."""
    root = tmp_path_factory.mktemp("checkout") / "repo"
    shutil.copytree(REPO / "studies", root / "studies")
    assert _run(root / "studies" / "quick.toml", root) == dict.fromkeys(STAGES, "ran")
    return root


def test_the_manifest_names_no_absolute_path(finished):
    text = (finished / "runs" / "quick" / "manifest.json").read_text()
    assert str(finished) not in text and str(finished.parent) not in text
    manifest = json.loads(text)
    assert manifest["study"] == "../../studies/quick.toml"
    assert "doe/dataset.csv" in manifest["stages"]["doe"]["outputs"]
    assert set(manifest["stages"]["export"]["outputs"]) >= {"export/crossing_table.h"}


def test_a_run_copied_elsewhere_is_up_to_date(finished, tmp_path):
    elsewhere = tmp_path / "elsewhere"
    shutil.copytree(finished / "runs", elsewhere / "runs")
    assert _run(finished / "studies" / "quick.toml", elsewhere) == dict.fromkeys(
        STAGES, "skipped")


def test_a_moved_checkout_is_up_to_date(finished, tmp_path):
    moved = tmp_path / "moved"
    shutil.move(finished, moved)
    try:
        assert _run(moved / "studies" / "quick.toml", moved) == dict.fromkeys(STAGES, "skipped")
    finally:
        shutil.move(moved, finished)


def test_a_changed_design_file_still_reruns_after_a_move(finished, tmp_path):
    moved = tmp_path / "copy"
    shutil.copytree(finished, moved)
    design = moved / "studies" / "designs" / "quick.toml"
    design.write_text(design.read_text() + "\n# a comment changes the file, not the trials\n")
    actions = _run(moved / "studies" / "quick.toml", moved)
    assert actions["doe"] == "ran"


def test_a_no_change_rerun_imports_no_numerical_library(finished):
    probe = ("import sys\nfrom surrogate.cli import main\n"
             "assert main(['run', 'studies/quick.toml', '--quiet']) == 0\n"
             "print('LOADED', *[m for m in ('pandas', 'matplotlib', 'cvxpy', 'sklearn')"
             " if m in sys.modules])\n")
    proc = subprocess.run([sys.executable, "-c", probe], cwd=finished, capture_output=True,
                          text=True)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "nothing to do" in proc.stdout
    assert proc.stdout.splitlines()[-1] == "LOADED"


def test_rerunning_a_stage_from_its_files_gives_the_same_outputs(finished):
    """The first run handed the FitSet and the table on as objects; a stage run alone
    reads them from the run directory, and writes the same files."""
    run = finished / "runs" / "quick"
    before = {p: (run / p).read_bytes() for p in ("optimise/table.csv",
                                                  "export/crossing_table.c",
                                                  "export/crossing_table.json")}
    study = finished / "studies" / "quick.toml"
    assert _run(study, finished, "--only", "optimise", "--force") == {"optimise": "ran"}
    assert _run(study, finished, "--only", "export", "--force") == {"export": "ran"}
    assert {p: (run / p).read_bytes() for p in before} == before
