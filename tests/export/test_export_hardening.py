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
        export_table(bad, tmp_path / "o", ["c"])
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


# ------------------------------------------------------- what the exports read --

def _grid_table(vc, ho, cav=None, tau=None, meta=None):
    """A table on the breakpoints ``vc`` x ``ho`` with values inside the default limits."""
    import numpy as np
    import pandas as pd

    from surrogate.crossing_table import CrossingTable

    vc, ho = np.asarray(vc, float), np.asarray(ho, float)
    V, H = (a.ravel() for a in np.meshgrid(vc, ho, indexing="ij"))
    frame = pd.DataFrame({"vc_m_s": V, "ho_m": H,
                          "cav_ns_mm": np.linspace(0.5, 6.0, V.size) if cav is None else cav,
                          "tau_nm": np.linspace(0.0, 0.5, V.size) if tau is None else tau,
                          "feasible": True})
    return CrossingTable(frame, vc, ho, dict(meta or {}))


HO = (0.02, 0.05)
Q26 = 2.0**-26  # one Q step of a vc axis up to 15 m/s


@pytest.mark.parametrize("vc,words", [
    ((3.0, 9.0, 3e9), ["vc_m_s breakpoint 3e+09", "2**30", "saturating"]),
    ((3.0, 3.0 + Q26, 15.0), ["positions 0 and 1", "two Q26 steps", "2.98e-08"]),
    ((3.0, 3.0 + 0.7 * Q26, 15.0), ["positions 0 and 1", "two Q26 steps", "2.98e-08"]),
    ((3.0, 3.0 + 1.5 * Q26, 15.0), ["positions 0 and 1", "two Q26 steps"]),
], ids=["saturates-int32", "one-q-step", "under-one-q-step", "midpoint-collapses"])
def test_integer_c_refuses_what_its_q_format_cannot_hold(vc, words):
    from surrogate.export import cint_sources, int_layout

    t = _grid_table(vc, HO)
    for make in (int_layout, cint_sources):
        with pytest.raises(InputError) as exc:
            make(t)
        assert "\n" not in str(exc.value)
        for w in words:
            assert w in str(exc.value), str(exc.value)


def test_integer_c_keeps_two_q_steps_and_a_finite_bound():
    import numpy as np

    from surrogate.export import int_layout

    L = int_layout(_grid_table((3.0, 3.0 + 2 * Q26, 15.0), HO))
    assert np.all(np.diff(L.vc_bp_q) >= 2)
    assert L.vc_bp_q[0] < L.vc_mid_q[0] < L.vc_bp_q[1]
    assert 0 < L.cav_bound_ns_mm < np.inf and 0 < L.tau_bound_nm < np.inf


def test_export_cli_refuses_a_saturating_breakpoint(tmp_path, capsys):
    path = tmp_path / "t.csv"
    _grid_table((3.0, 9.0, 3e9), HO).to_csv(path)
    out = tmp_path / "out"
    rc, cap = (main(["export", str(path), "--out", str(out), "--format", "cint"]),
               capsys.readouterr())
    _one_line_error(rc, cap, "3e+09", "integer-only C")
    assert not out.exists()


def test_float_c_refuses_breakpoints_whose_midpoint_collapses_in_single_precision():
    import numpy as np

    from surrogate.export import c_sources

    nxt = float(np.nextafter(np.float32(3.0), np.float32(4.0)))  # one float32 step above 3
    with pytest.raises(InputError, match="no policy midpoint strictly between them in single"):
        c_sources(_grid_table((3.0, nxt, 15.0), HO))
    two = float(np.nextafter(np.float32(nxt), np.float32(4.0)))
    c_sources(_grid_table((3.0, two, 15.0), HO))  # two steps: the midpoint is between


@pytest.mark.parametrize("fmt", ["c", "cint", "a2l"])
def test_values_beyond_single_precision_are_refused(fmt):
    from surrogate.export.writers import FORMAT_FILES

    meta = {"config": {"damper": {"cav_min_ns_mm": 0.0, "cav_max_ns_mm": 1e300}},
            "fallback": {"cav_ns_mm": 1.0}}
    t = _grid_table((3.0, 9.0), HO, cav=[0.5, 1.0, 1e300, 2.0], meta=meta)
    with pytest.raises(InputError, match="cav_ns_mm|single-precision|non-finite"):
        FORMAT_FILES[fmt](t, "crossing")


# -- ELF images given to the A2L (--elf) --

def _link(tmp_path, table, name, *flags, cc="arm-none-eabi-gcc", entry=None):
    """``table``'s float and integer C linked into ``name`` with ``cc``."""
    import subprocess

    from conftest import require_tool

    cc = require_tool(cc)
    d = tmp_path / f"{name}.src"
    export_table(table, d, ["c", "cint"])
    (d / "entry.c").write_text(entry or (
        '#include "crossing_table.h"\n#include "crossing_table_int.h"\n'
        "volatile float in_f = 10.0f;\nvolatile float sink_f;\nvolatile int32_t sink_q;\n"
        "void harness_entry(void) {\n"
        "    sink_f = crossing_cav(in_f, in_f) + crossing_tau_fixed(in_f, in_f)\n"
        "             + (float)crossing_policy(in_f, in_f);\n"
        "    sink_q = crossing_cav_int(1, 1) + crossing_tau_int(1, 1)"
        " + crossing_policy_int(1, 1);\n"
        "    for (;;) {\n    }\n}\n"))
    arm = ["-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16"]
    cmd = [cc, "-std=c99", "-O2", *(arm if "arm" in cc else ["-static"]), "-nostdlib",
           "-nostartfiles", "-Wl,-e,harness_entry", *flags, "-I", str(d), str(d / "entry.c"),
           str(d / "crossing_table.c"), str(d / "crossing_table_int.c"),
           *(["-lgcc"] if "arm" in cc else []), "-o", str(tmp_path / name)]
    r = subprocess.run(cmd, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return tmp_path / name


@pytest.fixture(scope="module")
def four_by_four():
    cfg = OptimiseConfig(grid=GridConfig(vc_m_s=(3.0, 6.0, 9.0, 12.0),
                                         ho_pct_wr=(25.0, 50.0, 75.0, 100.0)))
    return optimise_table(demo_fits(), cfg)


def _a2l_cli(tmp_path, capsys, table, elf):
    table.to_csv(tmp_path / "t44.csv")
    out = tmp_path / "a2l"
    rc = main(["export", str(tmp_path / "t44.csv"), "--format", "a2l", "--elf", str(elf),
               "--out", str(out)])
    return rc, capsys.readouterr(), out


def test_elf_of_another_table_is_refused(four_by_four, tmp_path, capsys):
    cfg = OptimiseConfig(grid=GridConfig(vc_m_s=(3.0, 5.0, 7.0, 9.0, 11.0, 13.0),
                                         ho_pct_wr=(25.0, 50.0, 100.0)))
    elf = _link(tmp_path, optimise_table(demo_fits(), cfg), "six_by_three.elf")
    rc, cap, out = _a2l_cli(tmp_path, capsys, four_by_four, elf)
    _one_line_error(rc, cap, "crossing_vc_bp", "24 bytes", "4 x 4", "16", "another table")
    assert not out.exists()


def test_elf_of_the_same_table_is_accepted(four_by_four, tmp_path, capsys):
    elf = _link(tmp_path, four_by_four, "fw.elf")
    rc, cap, out = _a2l_cli(tmp_path, capsys, four_by_four, elf)
    assert rc == 0, cap.err
    assert "crossing_int_policy" in (out / "crossing_table.a2l").read_text()


def test_elf_addresses_above_32_bits_are_refused(four_by_four, tmp_path, capsys):
    elf = _link(tmp_path, four_by_four, "high.elf", "-Wl,-Ttext-segment=0x200000000", cc="gcc")
    rc, cap, out = _a2l_cli(tmp_path, capsys, four_by_four, elf)
    _one_line_error(rc, cap, "0x2000", "32-bit", "64-bit", "below 0x100000000")
    assert not out.exists()


def test_elf_missing_part_of_a_source_file_names_the_symbol(four_by_four, tmp_path, capsys):
    # only c_AV is used: --gc-sections drops the tau and policy arrays of crossing_table.c
    entry = ('#include "crossing_table.h"\nvolatile float in_f = 10.0f;\nvolatile float s;\n'
             "void harness_entry(void) {\n    s = crossing_cav(in_f, in_f);\n"
             "    for (;;) {\n    }\n}\n")
    elf = _link(tmp_path, four_by_four, "gc.elf", "-ffunction-sections", "-fdata-sections",
                "-Wl,--gc-sections", entry=entry)
    rc, cap, out = _a2l_cli(tmp_path, capsys, four_by_four, elf)
    _one_line_error(rc, cap, "crossing_table.c", "but not crossing_", "--gc-sections")
    assert not out.exists()


def test_a_relocatable_object_is_not_a_linked_image(tmp_path):
    import subprocess

    from conftest import require_tool

    from surrogate.export import elf_addresses

    gcc = require_tool("gcc")
    (tmp_path / "x.c").write_text("const float crossing_vc_bp[2] = {3.0f, 6.0f};\n")
    subprocess.run([gcc, "-c", str(tmp_path / "x.c"), "-o", str(tmp_path / "x.o")], check=True)
    with pytest.raises(InputError, match="relocatable object"):
        elf_addresses(tmp_path / "x.o")


def test_symbols_of_the_wrong_kind_or_address_are_refused(four_by_four):
    from surrogate.export.a2l import ElfSymbol, a2l_objects, a2l_text, check_addresses

    full = {s: 0x1000 * (k + 1) for k, s in enumerate(a2l_objects("crossing"))
            if "_int_" not in s}  # every array of crossing_table.c
    assert check_addresses(four_by_four, "crossing", full) == full
    for entry, words in [
        (ElfSymbol(0x100, 16, "FUNC", 32), "FUNC symbol, not a data object"),
        (ElfSymbol(0x100, 12, "OBJECT", 32), "12 bytes"),
        (ElfSymbol(2**32 - 8, 16, "OBJECT", 32), "does not fit the 32-bit address"),
        (-1, "does not fit"), (2**32, "does not fit"), ("0x100", "must be an integer"),
    ]:
        with pytest.raises(InputError, match=words):
            a2l_text(four_by_four, "crossing", {**full, "crossing_vc_bp": entry})
