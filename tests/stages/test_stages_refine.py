"""The refine stage on the tiny study: two rounds, their table, a rerun that resumes,
and bad [refine] input refused in one line."""

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

from surrogate.errors import InputError
from surrogate.pipeline import load_study
from surrogate.stages.refine import ROUND_COLUMNS

REPO = Path(__file__).resolve().parents[2]


def _surrogate(cwd, *args):
    return subprocess.run([sys.executable, "-m", "surrogate", *args], cwd=cwd,
                          capture_output=True, text=True)


@pytest.fixture(scope="module")
def refined(tmp_path_factory):
    root = tmp_path_factory.mktemp("refine")
    shutil.copytree(REPO / "studies", root / "studies")
    proc = _surrogate(root, "refine", "studies/refine_quick.toml", "--quiet", "--jobs", "2")
    assert proc.returncode == 0, proc.stderr[-3000:]
    return root, root / "runs" / "refine_quick"


def test_two_rounds_run_and_rounds_csv_has_the_columns(refined):
    _, run = refined
    rounds = pd.read_csv(run / "refine" / "rounds.csv")
    assert rounds["round"].tolist() == [0, 1, 2]
    assert set(ROUND_COLUMNS) <= set(rounds.columns)
    assert {"error_delta_ec_j", "error_pitch_rate_t2_rad_s"} <= set(rounds.columns)
    assert {"coverage_delta_ec_j", "coverage_cdwo_s"} <= set(rounds.columns)
    assert rounds["coverage_delta_ec_j"].between(0, 1).all()
    assert rounds["trials_spent"].tolist() == [0, 20, 40]
    assert rounds["n_levels"].tolist() == [3, 4, 5]  # each round adds a height
    for f in ("rounds.json", "refine.png", "fits.json", "table.csv", "table.meta.json"):
        assert (run / "refine" / f).is_file(), f
    details = json.loads((run / "refine" / "rounds.json").read_text())["details"]
    assert [d.get("n_simulated") for d in details[1:]] == [20, 20]


def test_rounds_calibrate_the_intervals_on_the_closed_loops_before_them(refined):
    _, run = refined
    ok = [int((pd.read_csv(p)["status"] == "ok").sum())
          for p in (run / "verify" / "verify.csv", *(run / "refine" / f"round_{k}" / "verify.csv"
                                                     for k in (1, 2)))]

    def n_calibrated(path):
        cal = json.loads(path.read_text())["decision"]["calibration"]
        return cal["n"]["delta_ec_j"]["all"]

    assert n_calibrated(run / "refine" / "round_1" / "fits.json") == ok[0]
    assert n_calibrated(run / "refine" / "round_2" / "fits.json") == ok[0] + ok[1]
    assert n_calibrated(run / "verify" / "fits.calibrated.json") == ok[0]


def test_the_refined_fits_are_calibrated_on_the_last_closed_loop_only(refined):
    # the last round's closed loop, scored by the last fits: the calibration set
    # exchangeable with a later check of the refined table
    from surrogate.surfaces.fitset import FitSet
    from surrogate.verify.calibration import calibrate_fits

    _, run = refined
    last = run / "refine" / "round_2"
    written = json.loads((run / "refine" / "fits.calibrated.json").read_text())
    fits = FitSet.from_json(last / "fits.json")
    expected = calibrate_fits(fits, [pd.read_csv(last / "verify.csv")]).to_dict()
    got = written["decision"]["calibration"]
    assert got["n"] == expected["n"] and got["edges_m"] == pytest.approx(expected["edges_m"])
    # verify.csv holds 10 significant digits: the factors agree to about that
    def flat(factors):
        return [(m, lv, k, v) for m, per in sorted(factors.items())
                for lv, f in sorted(per.items()) for k, v in enumerate([f["all"], *f["bands"]])]

    for (m, lv, k, a), (*_, b) in zip(flat(got["factors"]), flat(expected["factors"]),
                                      strict=True):
        assert (a is None and b is None) or a == pytest.approx(b, rel=1e-6), (m, lv, k, a, b)
    ok = int((pd.read_csv(last / "verify.csv")["status"] == "ok").sum())
    assert written["decision"]["calibration"]["n"]["delta_ec_j"]["all"] == ok


def test_the_report_shows_the_rounds(refined):
    _, run = refined
    page = (run / "report.html").read_text()
    assert "Refinement: error and coverage per round" in page
    assert "trials_spent" in page or "trials spent" in page


def test_an_interrupted_refine_reruns_without_simulating_again(refined):
    root, run = refined
    manifest = json.loads((run / "manifest.json").read_text())
    manifest["stages"]["refine"] = {"running": True}  # as a killed run leaves it
    (run / "manifest.json").write_text(json.dumps(manifest))
    (run / "refine" / "rounds.csv").unlink()
    proc = _surrogate(root, "run", "studies/refine_quick.toml", "--quiet", "--jobs", "2")
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "refine    ran" in proc.stdout
    details = json.loads((run / "refine" / "rounds.json").read_text())["details"]
    assert [d["n_simulated"] for d in details[1:]] == [0, 0]


@pytest.mark.parametrize(("table", "match"), [
    ("budget_trials = -1", "refine.budget_trials"),
    ("budget_trials = 10\nrounds = 20", "leaves no trial per round"),
    ("budget_trials = 10\nper_round = 20", "exceeds budget_trials"),
    ("budget = 10", "unknown key 'refine.budget'"),
    ("budget_trials = 10\ncombine = 'mean'", "refine.combine"),
], ids=["negative", "too-many-rounds", "per-round", "unknown-key", "combine"])
def test_bad_refine_input_is_one_line(tmp_path, table, match):
    study = tmp_path / "s.toml"
    text = (REPO / "studies" / "quick.toml").read_text().replace(
        'design = "designs/quick.toml"', f'design = "{REPO / "studies/designs/quick.toml"}"')
    study.write_text(text + f"\n[refine]\n{table}\n")
    with pytest.raises(InputError, match=match) as exc:
        load_study(study)
    assert "\n" not in str(exc.value)


def test_refine_cli_without_a_refine_table_exits_2(tmp_path):
    proc = _surrogate(tmp_path, "refine", str(REPO / "studies" / "quick.toml"))
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and "[refine]" in proc.stderr
