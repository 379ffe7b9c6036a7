"""Absurd, corrupt or cut data and fits give one line and exit 2, never a silent fit."""

import json

import pytest

from surrogate.cli import main
from surrogate.errors import InputError
from surrogate.surfaces import FitSet
from surrogate.surfaces.synthetic import synthetic_dataset


@pytest.fixture(scope="module")
def fits_payload(tmp_path_factory):
    d = tmp_path_factory.mktemp("fits")
    df = synthetic_dataset(seed=0, n_failed=0)
    FitSet.fit_dataset(df, seed=0, cv_folds=5, select=False).to_json(d / "FITS.json")
    return json.loads((d / "FITS.json").read_text())


@pytest.fixture
def data_csv(tmp_path):
    path = tmp_path / "data.csv"
    synthetic_dataset(seed=0, n_failed=0).to_csv(path, index=False)
    return path


def _fails_in_one_line(capsys, argv, *words, absent=()):
    rc = main(argv)
    cap = capsys.readouterr()
    assert rc == 2, cap.out
    err = cap.err.strip()
    assert err.count("\n") == 0 and "Traceback" not in err
    for w in words:
        assert w in err, err
    for w in absent:
        assert w not in err, err
    return err


def _set(path, row, column, value):
    lines = path.read_text().splitlines()
    head = lines[0].split(",")
    cells = lines[row + 1].split(",")
    cells[head.index(column)] = value
    lines[row + 1] = ",".join(cells)
    path.write_text("\n".join(lines) + "\n")


@pytest.mark.parametrize("column,value", [
    ("delta_ec_j", "1e300"), ("delta_ec_j", "-1e300"), ("vc_m_s", "-4"), ("vc_m_s", "0"),
    ("ho_m", "-0.02"), ("cav_ns_mm", "-1"), ("dxw_max_m", "1e9"), ("cdwo_s", "1e200"),
], ids=["ec-huge", "ec-huge-neg", "vc-negative", "vc-zero", "ho-negative", "cav-negative",
        "dxw-huge", "cdwo-huge"])
def test_fit_refuses_absurd_values(data_csv, tmp_path, capsys, column, value):
    _set(data_csv, 7, column, value)
    out = tmp_path / "FITS.json"
    _fails_in_one_line(capsys, ["fit", str(data_csv), "--out", str(out)], column,
                       "plausible range", "row 7")
    assert not out.exists()


def test_fit_refuses_a_dataset_cut_inside_its_last_row(data_csv, tmp_path, capsys):
    text = data_csv.read_text().rstrip("\n")
    last = text.rsplit("\n", 1)[1]
    cut = last[: len(last) // 2]
    data_csv.write_text(text[: len(text) - len(last)] + cut)
    out = tmp_path / "FITS.json"
    _fails_in_one_line(capsys, ["fit", str(data_csv), "--out", str(out)], "truncated",
                       "header")
    assert not out.exists()


@pytest.mark.parametrize("seed", ["-3", "-1", "4294967296"])
def test_fit_negative_seed_is_one_line(data_csv, tmp_path, capsys, seed):
    _fails_in_one_line(capsys, ["fit", str(data_csv), "--out", str(tmp_path / "f.json"),
                                "--seed", seed], "seed", seed)


def test_cv_folds_zero_is_not_told_to_lower_it(data_csv, tmp_path, capsys):
    _fails_in_one_line(capsys, ["fit", str(data_csv), "--out", str(tmp_path / "f.json"),
                                "--cv-folds", "0"], "cv_folds", "2", absent=("lower",))
    from surrogate.surfaces.crossval import kfold_splits

    with pytest.raises(InputError, match="at least 2") as exc:
        kfold_splits(10, 0)
    assert "lower" not in str(exc.value)


def test_a_stray_height_is_named_not_blamed_on_cv_folds(data_csv, tmp_path, capsys):
    lines = data_csv.read_text().splitlines()
    head = lines[0].split(",")
    cells = lines[1].split(",")
    cells[head.index("ho_m")] = "0.06"
    data_csv.write_text("\n".join([*lines, ",".join(cells)]) + "\n")
    _fails_in_one_line(capsys, ["fit", str(data_csv), "--out", str(tmp_path / "f.json")],
                       "ho_m = 0.06 m", "only 1 trial", absent=("lower cv_folds",))


def _write(payload, path):
    path.write_text(json.dumps(payload))
    return path


def test_null_coefficient_is_refused_by_the_library(fits_payload, tmp_path):
    bad = json.loads(json.dumps(fits_payload))
    bad["fits"][3]["coefficients"][1] = None
    with pytest.raises(InputError, match="null or non-finite"):
        FitSet.from_json(_write(bad, tmp_path / "F.json"))


@pytest.mark.parametrize("edit", ["null", "short", "long", "exponents", "height", "limit",
                                  "box"])
def test_validate_refuses_broken_fits(fits_payload, data_csv, tmp_path, capsys, edit):
    bad = json.loads(json.dumps(fits_payload))
    entry = bad["fits"][2]
    if edit == "null":
        entry["coefficients"][0] = None
    elif edit == "short":
        entry["coefficients"] = entry["coefficients"][:-1]
    elif edit == "long":
        entry["coefficients"] = entry["coefficients"] + [1.0]
    elif edit == "exponents":
        entry["exponents"][0][0] = -1
    elif edit == "height":
        entry["ho_m"] = -0.02
    elif edit == "limit":
        bad["dxw_limit_m"] = -1
    else:
        bad["design_box"]["vc_m_s"] = [15.0, None]
    fits = _write(bad, tmp_path / "FITS.json")
    out = tmp_path / "val.csv"
    _fails_in_one_line(capsys, ["validate", str(fits), str(data_csv), "--out", str(out)],
                       "refit")
    assert not out.exists()


def test_optimise_refuses_fits_with_a_null_coefficient(fits_payload, tmp_path, capsys):
    bad = json.loads(json.dumps(fits_payload))
    bad["fits"][0]["coefficients"][0] = None
    fits = _write(bad, tmp_path / "FITS.json")
    out = tmp_path / "table.csv"
    _fails_in_one_line(capsys, ["optimise", str(fits), "--out", str(out)], "null")
    assert not out.exists()
