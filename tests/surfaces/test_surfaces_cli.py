"""``surrogate fit`` and ``surrogate validate`` from the command line."""

import json

import pytest
from surfaces_data import DATASETS, PAPER_CSV

from surrogate.cli import main
from surrogate.surfaces import FitSet
from surrogate.surfaces.synthetic import synthetic_dataset
from surrogate.surfaces.validation import VALIDATION_COLUMNS


@pytest.fixture
def csv(tmp_path):
    path = tmp_path / "data.csv"
    synthetic_dataset(seed=0, n_failed=4).to_csv(path, index=False)
    return path


def test_fit_writes_fits_and_prints_the_table(csv, tmp_path, capsys):
    out = tmp_path / "FITS.json"
    assert main(["fit", str(csv), "--out", str(out), "--coefficients"]) == 0
    text = capsys.readouterr().out
    assert "excluded 4" in text
    for word in ("delta_ec_j", "pitch_rate_t2_rad_s", "cdwo_s", "dxw_max_m", "rsquare",
                 "cv_rmse", "loo_rmse", "Model selection", "leave-one-height-out", "e00",
                 "d03"):
        assert word in text
    fs = FitSet.from_json(out)
    assert fs.digest() in text
    assert json.loads(out.read_text())["format"] == "surrogate-fits"


def test_fit_options_reach_the_library(csv, tmp_path, capsys):
    out = tmp_path / "FITS.json"
    rc = main(["fit", str(csv), "--out", str(out), "--seed", "3", "--cv-folds", "4",
               "--model", "dxw_max_m=poly22", "--nonnegative", "cdwo_s", "--no-select",
               "--figures", str(tmp_path / "figs")])
    assert rc == 0
    fs = FitSet.from_json(out)
    assert fs.info["settings"]["seed"] == 3 and fs.info["settings"]["cv_folds"] == 4
    assert {f.model for f in fs.entries if f.metric == "dxw_max_m"} == {"poly22"}
    assert fs.selection_table().empty
    assert (tmp_path / "figs" / "parity.png").is_file()


@pytest.mark.parametrize("args,match", [
    (["--model", "cdwo_s"], "METRIC=MODEL"),
    (["--model", "cdwo_s=poly77"], "poly"),
    (["--cv-folds", "1"], "cv_folds"),
], ids=["model-syntax", "model-name", "folds"])
def test_fit_errors_are_one_line_and_write_nothing(csv, tmp_path, capsys, args, match):
    out = tmp_path / "FITS.json"
    assert main(["fit", str(csv), "--out", str(out), *args]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("surrogate: error:") and "\n" not in err and match in err
    assert not out.exists() and not list(tmp_path.glob(".FITS*"))


def test_fit_missing_file(tmp_path, capsys):
    assert main(["fit", str(tmp_path / "no.csv"), "--out", str(tmp_path / "F.json")]) == 2
    assert "does not exist" in capsys.readouterr().err


@pytest.mark.parametrize("dataset_name", DATASETS)
def test_validate_prints_and_writes(dataset_name, csv, tmp_path, capsys):
    source = PAPER_CSV if dataset_name == "paper" else csv
    fits = tmp_path / "FITS.json"
    assert main(["fit", str(source), "--out", str(fits), "--no-select"]) == 0
    held = tmp_path / "held.csv"
    synthetic_dataset(seed=5, ho_levels_m=(0.03, 0.05)).to_csv(held, index=False)
    capsys.readouterr()
    assert main(["validate", str(fits), str(held)]) == 0
    text = capsys.readouterr().out
    assert "nrmse" in text and "all" in text
    table = (tmp_path / "FITS.validation.csv").read_text().splitlines()
    assert table[0] == ",".join(VALIDATION_COLUMNS)
    out = tmp_path / "v.csv"
    assert main(["validate", str(fits), str(held), "--out", str(out)]) == 0
    assert out.read_text().splitlines()[0] == table[0]
