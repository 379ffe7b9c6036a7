"""Export refuses out-of-range, non-finite and injected input; writes its files as one set."""

import json

import pytest

from surrogate.cli import main
from surrogate.errors import InputError
from surrogate.export import export_table
from surrogate.optimise import OptimiseConfig, demo_fits, optimise_table, read_table
from surrogate.optimise.config import GridConfig


@pytest.fixture(scope="module")
def small_table():
    cfg = OptimiseConfig(grid=GridConfig(vc_m_s=(3.0, 9.0, 15.0), ho_pct_wr=(25.0, 100.0)))
    return optimise_table(demo_fits(), cfg)


@pytest.fixture
def table_csv(small_table, tmp_path):
    path = tmp_path / "table.csv"
    small_table.to_csv(path)
    return path


def _export(table_csv, out, capsys, *extra):
    rc = main(["export", str(table_csv), "--out", str(out), "--format", "csv,json,c,dcm",
               *extra])
    return rc, capsys.readouterr()


def _edit_cell(path, column, value):
    lines = path.read_text().splitlines()
    head = lines[0].split(",")
    row = lines[1].split(",")
    row[head.index(column)] = value
    lines[1] = ",".join(row)
    path.write_text("\n".join(lines) + "\n")


def _one_line_error(rc, cap, *words):
    assert rc == 2
    err = cap.err.strip()
    assert err.count("\n") == 0 and "Traceback" not in cap.err
    for w in words:
        assert w in err
    return err


@pytest.mark.parametrize("column,value,word", [
    ("cav_ns_mm", "-5", "damper range"),
    ("cav_ns_mm", "99", "damper range"),
    ("tau_nm", "50", "motor limit"),
    ("tau_nm", "-0.5", "motor limit"),
], ids=["cav-negative", "cav-above-max", "tau-above-motor", "tau-negative"])
def test_export_refuses_values_out_of_range(table_csv, tmp_path, capsys, column, value, word):
    _edit_cell(table_csv, column, value)
    out = tmp_path / "out"
    rc, cap = _export(table_csv, out, capsys)
    _one_line_error(rc, cap, column, word)
    assert not out.exists()


def test_library_export_refuses_out_of_range_table(small_table, tmp_path):
    bad = optimise_table(demo_fits(), OptimiseConfig(
        grid=GridConfig(vc_m_s=(3.0, 9.0, 15.0), ho_pct_wr=(25.0, 100.0))))
    bad.frame.loc[0, "cav_ns_mm"] = -5.0
    with pytest.raises(InputError, match="damper range"):
        export_table(bad, ["c"], tmp_path / "o")
    assert not (tmp_path / "o").exists()


def test_nonpositive_breakpoints_refused(table_csv, tmp_path, capsys):
    text = table_csv.read_text().replace("\n3,", "\n-3,")
    table_csv.write_text(text)
    rc, cap = _export(table_csv, tmp_path / "out", capsys)
    _one_line_error(rc, cap, "vc_m_s breakpoints", "positive")


@pytest.mark.parametrize("fallback", ["NaN", "Infinity", '"high"', "null", "[1, 2]"],
                         ids=["nan", "inf", "string", "null", "list"])
def test_bad_fallback_in_metadata_is_refused(table_csv, tmp_path, capsys, fallback):
    side = table_csv.with_suffix(".meta.json")
    text = side.read_text()
    meta = json.loads(text)
    meta["fallback"]["cav_ns_mm"] = "PLACEHOLDER"
    side.write_text(json.dumps(meta).replace('"PLACEHOLDER"', fallback))
    out = tmp_path / "out"
    rc, cap = _export(table_csv, out, capsys)
    _one_line_error(rc, cap, "fallback")
    assert not out.exists()


@pytest.mark.parametrize("doc", ["[]", '{"fallback": "x"}', "3"], ids=["list", "str", "num"])
def test_metadata_that_is_not_an_object_is_one_line(table_csv, tmp_path, capsys, doc):
    table_csv.with_suffix(".meta.json").write_text(doc)
    rc, cap = _export(table_csv, tmp_path / "out", capsys)
    _one_line_error(rc, cap, "meta")


@pytest.mark.parametrize("key", ["method", "tau_source", "fits_sha256", "config_sha256"])
@pytest.mark.parametrize("value", ["*/ #error injected /*", "a\nb", "x" * 200, 3],
                         ids=["comment", "newline", "long", "number"])
def test_text_that_would_reach_generated_code_is_refused(table_csv, tmp_path, capsys, key,
                                                          value):
    side = table_csv.with_suffix(".meta.json")
    meta = json.loads(side.read_text())
    meta[key] = value
    side.write_text(json.dumps(meta))
    out = tmp_path / "out"
    rc, cap = _export(table_csv, out, capsys)
    _one_line_error(rc, cap, key)
    assert not out.exists()


def test_library_c_sources_refuse_injected_method(small_table):
    from surrogate.export import c_sources

    t = read_table.__globals__["CrossingTable"](small_table.frame, small_table.vc_m_s,
                                                small_table.ho_m, dict(small_table.meta))
    t.meta["method"] = "*/ #error injected /*"
    with pytest.raises(InputError, match="method"):
        c_sources(t)


def test_exported_json_is_strict_and_valid(table_csv, tmp_path, capsys):
    out = tmp_path / "out"
    rc, _ = _export(table_csv, out, capsys)
    assert rc == 0
    doc = json.loads((out / "crossing_table.json").read_text(),
                     parse_constant=lambda c: pytest.fail(f"non-standard JSON {c}"))
    assert doc["fallback"]["cav_ns_mm"] == 6.4
    assert "nan" not in (out / "crossing_table.dcm").read_text().lower()


def test_export_folder_is_written_as_one_set(table_csv, tmp_path, capsys, monkeypatch):
    """A failure on the last file leaves the earlier export untouched and no temporary."""
    out = tmp_path / "out"
    rc, _ = _export(table_csv, out, capsys)
    assert rc == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    _edit_cell(table_csv, "cav_ns_mm", "0.5")

    import surrogate._atomic as atomic

    real = atomic._write_tmp

    def failing(path, data):
        if path.name.endswith(".dcm"):
            raise OSError(28, "No space left on device")
        return real(path, data)

    monkeypatch.setattr(atomic, "_write_tmp", failing)
    rc, cap = _export(table_csv, out, capsys)
    err = _one_line_error(rc, cap, "disk is full", "crossing_table.dcm")
    assert ".tmp" not in err
    after = {p.name: p.read_bytes() for p in out.iterdir()}
    assert after == before


def test_a_grid_with_too_many_breakpoints_is_refused_before_any_work():
    with pytest.raises(InputError, match="45001 breakpoints, more than the 1000"):
        GridConfig(vc_m_s=tuple(3.0 + 1e-4 * i for i in range(45001)))


def test_table_and_its_sidecar_are_written_as_one_set(small_table, tmp_path, monkeypatch):
    import surrogate._atomic as atomic

    path = tmp_path / "t.csv"
    small_table.to_csv(path)
    before = (path.read_bytes(), path.with_suffix(".meta.json").read_bytes())
    real = atomic._write_tmp

    def full(p, data):
        if p.name.endswith(".meta.json"):
            raise OSError(28, "No space left on device")
        return real(p, data)

    monkeypatch.setattr(atomic, "_write_tmp", full)
    t2 = read_table(path)
    t2.frame.loc[0, "cav_ns_mm"] = 0.5
    with pytest.raises(InputError, match="disk is full"):
        t2.to_csv(path)
    assert (path.read_bytes(), path.with_suffix(".meta.json").read_bytes()) == before
