"""The A2L parses with pya2l and agrees with the symbol layout of the linked C exports."""

import logging
import re
import subprocess

import numpy as np
import pytest
from conftest import require_tool
from pya2l.a2lparser import A2LParser
from pya2l.api.inspect import AxisPts, Characteristic

from surrogate.errors import InputError
from surrogate.export import export_table, policy_codes
from surrogate.export.a2l import a2l_objects, a2l_text, elf_addresses
from surrogate.export.cint import int_layout

C_TO_A2L = {"float": "FLOAT32_IEEE", "double": "FLOAT64_IEEE", "int16_t": "SWORD",
            "int32_t": "SLONG", "unsigned char": "UBYTE", "uint8_t": "UBYTE"}

ENTRY = r"""
#include "crossing_table.h"
#include "crossing_table_int.h"
volatile float in_f = 10.0f;
volatile int32_t in_q = 655360;
volatile float sink_f;
volatile int32_t sink_q;
void harness_entry(void)
{
    sink_f = crossing_cav(in_f, in_f) + crossing_tau_fixed(in_f, in_f)
             + (float)crossing_policy(in_f, in_f);
    sink_q = crossing_cav_int(in_q, in_q) + crossing_policy_int(in_q, in_q);
    for (;;) {
    }
}
"""


@pytest.fixture(autouse=True)
def _quiet_parser():
    logging.getLogger("pya2l").setLevel(logging.WARNING)


def _parse(tmp_path, text):
    path = tmp_path / "t.a2l"
    path.write_text(text, encoding="latin-1")
    return A2LParser().parse(str(path), in_memory=True)


def _c_declarations(tmp_path):
    """C symbol -> (C type, dimensions) from the extern declarations of both headers."""
    decl = {}
    for h in ("crossing_table.h", "crossing_table_int.h"):
        text = (tmp_path / h).read_text()
        for m in re.finditer(r"extern const ((?:unsigned )?\w+) (\w+)((?:\[[\w -]+\])+);", text):
            dims = re.findall(r"\[([\w -]+)\]", m.group(3))
            decl[m.group(2)] = (m.group(1), dims)
    return decl


@pytest.fixture(scope="module")
def firmware(paper_table, tmp_path_factory):
    """The float and integer exports linked for a Cortex-M4: ELF, symbol table, declarations."""
    require_tool("arm-none-eabi-gcc")
    d = tmp_path_factory.mktemp("fw")
    export_table(paper_table, d, ["c", "cint"])
    (d / "entry.c").write_text(ENTRY)
    elf = d / "fw.elf"
    cmd = ["arm-none-eabi-gcc", "-std=c99", "-Wall", "-Wextra", "-Werror", "-O2",
           "-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16",
           "-nostdlib", "-nostartfiles", "-Wl,-e,harness_entry", "-I", str(d),
           str(d / "entry.c"), str(d / "crossing_table.c"), str(d / "crossing_table_int.c"),
           "-lgcc", "-o", str(elf)]
    r = subprocess.run(cmd, capture_output=True, text=True)
    assert r.returncode == 0 and r.stderr == "", r.stderr
    nm = subprocess.run(["arm-none-eabi-nm", "-S", str(elf)], capture_output=True, text=True,
                        check=True).stdout
    syms = {}
    for line in nm.splitlines():
        parts = line.split()
        if len(parts) == 4:
            syms[parts[3]] = (int(parts[0], 16), int(parts[1], 16))
    return elf, syms, _c_declarations(d)


def test_a2l_agrees_with_the_linked_symbols(paper_table, firmware, tmp_path):
    elf, syms, decl = firmware
    addresses = elf_addresses(elf)
    db = _parse(tmp_path, a2l_text(paper_table, "crossing", addresses))
    t = paper_table
    dims = {"CROSSING_N_VC": t.vc_m_s.size, "CROSSING_N_HO": t.ho_m.size,
            "CROSSING_INT_N_VC": t.vc_m_s.size, "CROSSING_INT_N_HO": t.ho_m.size}
    size = {"UBYTE": 1, "SWORD": 2, "SLONG": 4, "FLOAT32_IEEE": 4, "FLOAT64_IEEE": 8}
    objs = a2l_objects("crossing")
    assert set(objs) == set(decl)  # every C array is described, and nothing else
    for sym, (kind, dtype) in objs.items():
        ctype, cdims = decl[sym]
        assert C_TO_A2L[ctype] == dtype, sym
        shape = tuple(dims[x] if x in dims else dims[x.removesuffix(" - 1u")] - 1 for x in cdims)
        addr, nbytes = syms[sym]
        assert nbytes == int(np.prod(shape)) * size[dtype], sym
        if kind == "AXIS_PTS":
            a = AxisPts(db.session, sym)
            assert (a.address, a.maxAxisPoints) == (addr, shape[0]), sym
            assert a.depositAttr.axes["x"]["axis_pts"].data_type == dtype, sym
            assert a.symbolLink.symbolLink == sym
        else:
            c = Characteristic(db.session, sym)
            assert (c.type, c.address) == ("MAP", addr), sym
            assert c.fnc_np_shape == shape, sym
            assert c.deposit.fncValues.data_type == dtype, sym
            # values stored as the C array z[i_vc][j_ho]: all Y of one X, then the next X
            assert c.deposit.fncValues.indexMode == "COLUMN_DIR", sym
            assert c.symbolLink.symbolLink == sym
            ax = [d.axisPtsRef.name for d in c.axisDescriptions]
            assert ax[0].endswith("vc_bp"), (sym, ax)
            assert ax[1] == ax[0].replace("vc_bp", "ho_bp"), (sym, ax)
            assert [d.compuMethod.unit for d in c.axisDescriptions] == ["m/s", "m"]


def test_conversions_reproduce_the_table(paper_table, tmp_path):
    db = _parse(tmp_path, a2l_text(paper_table, "xing"))
    t, L = paper_table, int_layout(paper_table)
    units = {}
    for sym, col, qt in (("xing_cav_q16", "cav_ns_mm", L.cav), ("xing_tau_q16", "tau_nm", L.tau),
                         ("xing_int_cav", "cav_ns_mm", L.cav), ("xing_int_tau", "tau_nm", L.tau)):
        c = Characteristic(db.session, sym)
        cm = c.compuMethod
        assert cm.conversionType == "LINEAR"
        phys = cm.coeffs_linear.a * qt.q.astype(float) + cm.coeffs_linear.b
        err = np.abs(phys - t.grid(col))
        assert err.max() <= qt.max_error * 1.001 + 1e-12, (sym, err.max())
        units[sym] = cm.unit
        assert c.address == 0  # no ELF: addresses are left for a tool to fill in
    assert units["xing_cav_q16"] == "N s/mm" and units["xing_tau_q16"] == "N m"
    for sym, frac in (("xing_int_vc_bp", L.vc_frac_bits), ("xing_int_ho_bp", L.ho_frac_bits)):
        a = AxisPts(db.session, sym)
        assert a.compuMethod.coeffs_linear.a == pytest.approx(2.0**-frac, rel=1e-9)
    assert Characteristic(db.session, "xing_cav_table").compuMethod.unit == "N s/mm"
    pol = Characteristic(db.session, "xing_policy_table").compuMethod
    assert pol.conversionType == "TAB_VERB"
    assert "constant" in str(pol.tab_verb) and "hold-speed" in str(pol.tab_verb)
    assert set(np.unique(policy_codes(t))) <= {0, 1}


def test_elf_without_the_tables_is_refused(tmp_path, paper_table):
    with pytest.raises(InputError, match="does not exist"):
        elf_addresses(tmp_path / "nope.elf")
    (tmp_path / "bad.elf").write_bytes(b"not an elf")
    with pytest.raises(InputError, match="not a readable ELF"):
        elf_addresses(tmp_path / "bad.elf")
    with pytest.raises(InputError, match="none of the table symbols"):
        a2l_text(paper_table, "crossing", {"main": 0x8000})


def test_export_cli_writes_a2l_with_elf_addresses(paper_table, firmware, tmp_path, capsys):
    from surrogate.cli import main

    elf, syms, _ = firmware
    paper_table.to_csv(tmp_path / "t.csv")
    assert main(["export", str(tmp_path / "t.csv"), "--format", "a2l", "--elf", str(elf),
                 "--out", str(tmp_path / "o")]) == 0
    text = (tmp_path / "o" / "crossing_table.a2l").read_text()
    addr = syms["crossing_cav_table"][0]
    assert re.search(rf"CHARACTERISTIC crossing_cav_table .* MAP 0x{addr:X} ", text)
    assert main(["export", str(tmp_path / "t.csv"), "--format", "a2l", "--elf",
                 str(tmp_path / "missing.elf"), "--out", str(tmp_path / "p")]) == 2
    err = capsys.readouterr().err
    assert "missing.elf" in err and "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "p").exists()
