"""The C exports built for a target: single precision on a Cortex-M4F, no 64-bit division on a
Cortex-M0, the image's symbols giving the A2L's addresses."""

import re
import subprocess

import pytest
from conftest import require_tool
from test_export_flight import _table

from surrogate.control.flight import FlightLawParams
from surrogate.errors import InputError
from surrogate.export import FORMAT_FILES, elf_addresses
from surrogate.export.target import TARGETS, build_target, image_name, target_compiler

M4F = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-O2", "-mcpu=cortex-m4", "-mthumb",
       "-mfpu=fpv4-sp-d16", "-mfloat-abi=hard", "-Wdouble-promotion"]
M0 = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-O2", "-mcpu=cortex-m0",
      "-mthumb", "-mfloat-abi=soft"]
BARE = ["-nostdlib", "-nostartfiles", "-Wl,-e,harness_entry", "-lgcc"]

# the ARM EABI's and libgcc's double-precision routines (arithmetic, compare, conversions)
DOUBLE_HELPER = re.compile(r"^(__aeabi_d\w*|__aeabi_[fil]2d|__aeabi_ul2d|__aeabi_l2d|"
                           r"__\w+df\d?|__\w*df[a-z]+\d?)$")
# 64-bit integer division (and multiplication) routines
WIDE_DIVISION = re.compile(r"^__aeabi_u?ldivmod$|^__(u?div|u?mod)di3$")

FLOAT_ENTRY = r"""
#include "crossing_table.h"
volatile float in_vc = 10.0f;
volatile float in_ho = 0.05f;
volatile float sink;
static crossing_flight_state st;
void harness_entry(void)
{
    float t = 0.0f;
    crossing_flight_reset(&st);
    sink = crossing_cav(in_vc, in_ho) + crossing_tau(in_vc, in_ho)
           + crossing_cav_fixed(in_vc, in_ho) + crossing_tau_fixed(in_vc, in_ho)
           + (float)crossing_policy(in_vc, in_ho)
           + (float)crossing_flight_step(&st, in_vc, in_ho, in_vc, in_ho, in_vc, in_ho, &t) + t;
    for (;;) {
    }
}
"""

INT_ENTRY = r"""
#include "crossing_table_int.h"
volatile int32_t in_vc = 655360;
volatile int32_t in_ho = 100000;
volatile int32_t sink;
void harness_entry(void)
{
    sink = crossing_cav_int(in_vc, in_ho) + crossing_tau_int(in_vc, in_ho)
           + crossing_policy_int(in_vc, in_ho);
    for (;;) {
    }
}
"""


@pytest.fixture(scope="module")
def law_table():
    return _table(FlightLawParams())


def _link(tmp_path, flags, entry, fmt, table, extra=""):
    """Link the ``fmt`` export of ``table`` with ``entry``; the symbols of the image (nm)."""
    cc = require_tool("arm-none-eabi-gcc")
    for name, text in FORMAT_FILES[fmt](table, "crossing").items():
        (tmp_path / name).write_text(text)
    (tmp_path / "entry.c").write_text(entry + extra)
    elf = tmp_path / "fw.elf"
    src = "crossing_table.c" if fmt == "c" else "crossing_table_int.c"
    r = subprocess.run([cc, *flags, "-I", str(tmp_path), str(tmp_path / "entry.c"),
                        str(tmp_path / src), *BARE, "-o", str(elf)], capture_output=True,
                       text=True)
    assert r.returncode == 0 and r.stderr == "", r.stderr
    return _nm(elf)


def _nm(elf):
    nm = subprocess.run([require_tool("arm-none-eabi-nm"), str(elf)], capture_output=True,
                        text=True, check=True).stdout
    return {line.split()[-1] for line in nm.splitlines() if line.strip()}


def test_float_module_with_its_flight_law_is_single_precision_on_cortex_m4f(law_table,
                                                                          tmp_path):
    syms = _link(tmp_path, M4F, FLOAT_ENTRY, "c", law_table)
    assert {"crossing_cav", "crossing_tau_fixed", "crossing_policy",
            "crossing_flight_step"} <= syms
    assert not sorted(s for s in syms if DOUBLE_HELPER.search(s)), syms
    # the check can fail: one double operation pulls a routine in
    (tmp_path / "d").mkdir()
    bad = _link(tmp_path / "d", M4F[:-1], FLOAT_ENTRY,
                "c", law_table, "volatile double in_d = 0.1;\n"
                "double twice(void) { return in_d * in_d + in_d; }\n")
    assert sorted(s for s in bad if DOUBLE_HELPER.search(s)), bad


def test_integer_module_has_no_64_bit_division_on_cortex_m0(paper_table, tmp_path):
    syms = _link(tmp_path, M0, INT_ENTRY, "cint", paper_table)
    assert {"crossing_cav_int", "crossing_tau_int", "crossing_policy_int"} <= syms
    assert not sorted(s for s in syms if WIDE_DIVISION.search(s)), syms
    assert "__aeabi_lmul" not in syms  # nor a 64-bit multiplication
    # the check can fail: a 64-bit division pulls the routine in
    (tmp_path / "d").mkdir()
    bad = _link(tmp_path / "d", M0, INT_ENTRY, "cint", paper_table,
                "volatile uint64_t in_w = 3u;\n"
                "uint64_t share(void) { return (in_w << 40) / in_w; }\n")
    assert "__aeabi_uldivmod" in bad


@pytest.mark.parametrize("target", sorted(TARGETS))
def test_build_target_gives_an_image_with_the_table_symbols(law_table, tmp_path, target):
    require_tool("arm-none-eabi-gcc" if target.startswith("cortex") else "gcc")
    sources = {**FORMAT_FILES["c"](law_table, "ecu"), **FORMAT_FILES["cint"](law_table, "ecu")}
    image = build_target(target, sources, "ecu")
    path = tmp_path / image_name(target, "ecu")
    path.write_bytes(image)
    assert image[:4] == b"\x7fELF"
    syms = elf_addresses(path)
    for sym, size in (("ecu_cav_table", 4 * law_table.vc_m_s.size * law_table.ho_m.size),
                      ("ecu_int_vc_bp", 4 * law_table.vc_m_s.size)):
        assert syms[sym].kind == "OBJECT" and syms[sym].size_bytes == size, sym
    assert syms["ecu_flight_step"].kind == "FUNC"
    if target != "host":
        assert syms["ecu_cav_table"].address_bits == 32


def test_the_cortex_m4_image_has_no_double_helper(law_table, tmp_path):
    require_tool("arm-none-eabi-gcc")
    path = tmp_path / "m4.elf"
    path.write_bytes(build_target("cortex-m4", FORMAT_FILES["c"](law_table, "crossing")))
    syms = _nm(path)
    assert "crossing_flight_step" in syms
    assert not sorted(s for s in syms if DOUBLE_HELPER.search(s)), syms


def test_a_missing_compiler_is_one_line_naming_the_target_and_the_fix(monkeypatch):
    monkeypatch.setenv("PATH", "/nonexistent")
    monkeypatch.delenv("CC", raising=False)
    with pytest.raises(InputError) as e:
        target_compiler("cortex-m0")
    msg = str(e.value)
    assert "\n" not in msg and "'cortex-m0'" in msg and "arm-none-eabi-gcc" in msg
    assert "apt install gcc-arm-none-eabi" in msg
    with pytest.raises(InputError, match="'host' needs cc or gcc"):
        target_compiler("host")


def test_unknown_target_and_no_c_source_are_refused():
    with pytest.raises(InputError, match="must be one of host, cortex-m4, cortex-m0, got 'avr'"):
        target_compiler("avr")
    require_tool("gcc")
    with pytest.raises(InputError, match="add c or cint"):
        build_target("host", {"x.h": ""})
