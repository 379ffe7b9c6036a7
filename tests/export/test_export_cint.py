"""The integer-only C export: no float operation, bit-exact with the reference, within its bound."""

import re
import subprocess

import numpy as np
import pytest
from conftest import require_tool

from surrogate.export import export_table, lookup, policy_codes
from surrogate.export.cint import int_layout, lookup_int, lookup_policy_int, to_q

FLAGS = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-O2"]
SAN = ["-fsanitize=address,undefined", "-fno-sanitize-recover=all", "-g"]

HARNESS = r"""
#include <stdio.h>
#include "crossing_table_int.h"
int main(void)
{
    int32_t in[2];
    while (fread(in, sizeof(int32_t), 2, stdin) == 2) {
        int32_t out[3];
        out[0] = crossing_cav_int(in[0], in[1]);
        out[1] = crossing_tau_int(in[0], in[1]);
        out[2] = crossing_policy_int(in[0], in[1]);
        if (fwrite(out, sizeof(int32_t), 3, stdout) != 3) {
            return 1;
        }
    }
    return 0;
}
"""

ENTRY = r"""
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

FLOAT_ENTRY = r"""
#include "crossing_table.h"
volatile float in_vc = 10.0f;
volatile float in_ho = 0.05f;
volatile float sink;
void harness_entry(void)
{
    sink = crossing_cav(in_vc, in_ho) + crossing_cav_fixed(in_vc, in_ho);
    for (;;) {
    }
}
"""

# soft-float helpers of the ARM EABI and libgcc: any of them means a float operation
SOFT_FLOAT = re.compile(r"\b(__aeabi_[fd]\w*|__aeabi_[iul]2[fd]|__aeabi_[fd]2\w+|"
                        r"__\w+[sd]f[0-9]?\b|__(?:float|fix)\w*[sd]f\w*)\b")


def _points(L, n=10000, seed=1):
    rng = np.random.default_rng(seed)
    t_vc = np.asarray(L.vc_bp_q, float) / 2.0**L.vc_frac_bits
    t_ho = np.asarray(L.ho_bp_q, float) / 2.0**L.ho_frac_bits
    vc = rng.uniform(t_vc[0] - 3, t_vc[-1] + 3, n)
    ho = rng.uniform(t_ho[0] - 0.02, t_ho[-1] + 0.02, n)
    k = n // 10
    vc[:k] = rng.choice(t_vc, k)
    ho[k:2 * k] = rng.choice(t_ho, k)
    return vc, ho


@pytest.fixture(scope="module")
def layout(paper_table):
    return int_layout(paper_table)


def test_reference_is_within_the_stated_bound(paper_table, layout):
    t, L = paper_table, layout
    vc, ho = _points(L)
    vq, hq = to_q(vc, L.vc_frac_bits), to_q(ho, L.ho_frac_bits)
    for col, qt, bound in (("cav_ns_mm", L.cav, L.cav_bound_ns_mm),
                           ("tau_nm", L.tau, L.tau_bound_nm)):
        z = t.grid(col).astype(float)
        ref = lookup(z, t.vc_m_s, t.ho_m, vc, ho, 0.0)
        got = qt.offset + qt.scale * lookup_int(qt.q, L.vc_bp_q, L.ho_bp_q, vq, hq).astype(float)
        err = np.abs(got - ref)
        assert err.max() <= bound, (col, err.max(), bound)
        # the bound is not vacuous: within 40x of the error actually seen, and small
        assert bound < 40 * err.max() and bound < 1e-3 * np.ptp(z), (col, bound, err.max())


def _build_host(tmp_path, extra):
    export_table_dir = tmp_path
    (export_table_dir / "harness.c").write_text(HARNESS)
    exe = tmp_path / "harness"
    cmd = ["gcc", *FLAGS, *extra, "-I", str(tmp_path), str(tmp_path / "harness.c"),
           str(tmp_path / "crossing_table_int.c"), "-o", str(exe)]
    r = subprocess.run(cmd, capture_output=True, text=True)
    assert r.returncode == 0 and r.stderr == "", r.stderr
    return exe


@pytest.mark.parametrize("extra", [[], ["-ffast-math"], SAN, ["-Ofast", *SAN]],
                         ids=["plain", "fast-math", "asan-ubsan", "ofast-asan-ubsan"])
def test_c_matches_the_reference_bit_for_bit(paper_table, layout, tmp_path, extra):
    require_tool("gcc")
    export_table(paper_table, tmp_path, ["cint"])
    exe = _build_host(tmp_path, extra)
    L = layout
    vc, ho = _points(L, seed=2)
    vq, hq = to_q(vc, L.vc_frac_bits), to_q(ho, L.ho_frac_bits)
    # the extremes of the int32 range are clamped like any out-of-range input
    vq[:4] = [-(2**31), 2**31 - 1, 0, -1]
    hq[4:8] = [-(2**31), 2**31 - 1, 0, -1]
    data = np.stack([vq, hq], axis=1).astype(np.int32).tobytes()
    r = subprocess.run([str(exe)], input=data, capture_output=True)
    assert r.returncode == 0 and r.stderr == b"", r.stderr.decode()
    out = np.frombuffer(r.stdout, dtype=np.int32).reshape(-1, 3)
    assert out.shape == (vc.size, 3)
    assert np.array_equal(out[:, 0], lookup_int(L.cav.q, L.vc_bp_q, L.ho_bp_q, vq, hq))
    assert np.array_equal(out[:, 1], lookup_int(L.tau.q, L.vc_bp_q, L.ho_bp_q, vq, hq))
    pol = lookup_policy_int(policy_codes(paper_table), L.vc_mid_q, L.ho_mid_q, vq, hq)
    assert np.array_equal(out[:, 2], pol)


def test_host_build_without_float_registers(paper_table, tmp_path):
    """-mgeneral-regs-only rejects any float or double operation in the source."""
    require_tool("gcc")
    export_table(paper_table, tmp_path, ["cint"])
    r = subprocess.run(["gcc", *FLAGS, "-mgeneral-regs-only", "-c",
                        str(tmp_path / "crossing_table_int.c"), "-o", str(tmp_path / "q.o")],
                       capture_output=True, text=True)
    assert r.returncode == 0 and r.stderr == "", r.stderr


def _arm_link(tmp_path, entry, sources):
    (tmp_path / "entry.c").write_text(entry)
    elf = tmp_path / "m0.elf"
    cmd = ["arm-none-eabi-gcc", *FLAGS, "-mcpu=cortex-m0", "-mthumb", "-mfloat-abi=soft",
           "-nostdlib", "-nostartfiles", "-Wl,-e,harness_entry", "-I", str(tmp_path),
           str(tmp_path / "entry.c"), *[str(tmp_path / s) for s in sources], "-lgcc",
           "-o", str(elf)]
    r = subprocess.run(cmd, capture_output=True, text=True)
    assert r.returncode == 0 and r.stderr == "", r.stderr
    nm = subprocess.run(["arm-none-eabi-nm", str(elf)], capture_output=True, text=True,
                        check=True).stdout
    return {line.split()[-1] for line in nm.splitlines() if line.strip()}


def test_cortex_m0_links_no_soft_float_routine(paper_table, tmp_path):
    require_tool("arm-none-eabi-gcc")
    export_table(paper_table, tmp_path, ["c", "cint"])
    syms = _arm_link(tmp_path, ENTRY, ["crossing_table_int.c"])
    assert {"crossing_cav_int", "crossing_tau_int", "crossing_policy_int"} <= syms
    assert not sorted(s for s in syms if SOFT_FLOAT.search(s)), syms
    # the check can fail: the float lookups of crossing_table.c do pull them in
    (tmp_path / "float").mkdir()
    export_table(paper_table, tmp_path / "float", ["c"])
    fsyms = _arm_link(tmp_path / "float", FLOAT_ENTRY, ["crossing_table.c"])
    assert sorted(s for s in fsyms if SOFT_FLOAT.search(s)), fsyms


def test_header_states_the_scaling_and_bound(paper_table, layout, tmp_path):
    export_table(paper_table, tmp_path, ["cint"])
    h = (tmp_path / "crossing_table_int.h").read_text()
    assert f"#define CROSSING_INT_VC_FRAC_BITS {layout.vc_frac_bits}" in h
    assert f"#define CROSSING_CAV_INT_MAX_ERROR {layout.cav_bound_ns_mm:.6g}" in h
    c = (tmp_path / "crossing_table_int.c").read_text()
    assert not re.search(r"\b(float|double)\b", c)


def test_breakpoints_that_collapse_in_fixed_point_are_refused(paper_table):
    from surrogate.crossing_table import CrossingTable
    from surrogate.errors import InputError

    t = paper_table
    vc = t.vc_m_s.copy()
    vc[1] = vc[0] + 1e-12
    frame = t.frame.copy()
    frame["vc_m_s"] = np.repeat(vc, t.ho_m.size)
    bad = CrossingTable(frame, vc, t.ho_m, t.meta)
    with pytest.raises(InputError, match="vc_m_s breakpoints"):
        int_layout(bad)


PARTS_HARNESS = r"""
#include <stdio.h>
#include "crossing_table_int.c"
int main(void)
{
    uint32_t in[4];
    while (fread(in, sizeof(uint32_t), 4, stdin) == 4) {
        int32_t out[2];
        out[0] = (int32_t)crossing_int_frac(in[0], in[1]);
        out[1] = crossing_int_round(in[2], in[3], out[0]);
        if (fwrite(out, sizeof(int32_t), 2, stdout) != 2) {
            return 1;
        }
    }
    return 0;
}
"""


def test_32_bit_fraction_and_rounding_equal_the_wide_arithmetic(paper_table, tmp_path):
    """The long division and the split blend of the C against the exact 64-bit formulas of
    ``lookup_int`` over their whole domain's corners and at random."""
    require_tool("gcc")
    export_table(paper_table, tmp_path, ["cint"])
    (tmp_path / "parts.c").write_text(PARTS_HARNESS)
    exe = tmp_path / "parts"
    r = subprocess.run(["gcc", *FLAGS, *SAN, "-Wno-unused-function", "-I", str(tmp_path),
                        str(tmp_path / "parts.c"), "-o", str(exe)], capture_output=True,
                       text=True)
    assert r.returncode == 0 and r.stderr == "", r.stderr
    rng = np.random.default_rng(7)
    n = 200000
    w = np.concatenate([[1, 1, 2, 2**31 - 1, 2**31 - 1, 2**31 - 2, 3, 2**30],
                        rng.integers(1, 2**31, n // 2), rng.integers(1, 2**16, n // 2)])
    dx = np.concatenate([[0, 1, 1, 2**31 - 1, 2**31 - 2, 0, 2, 2**30 - 1],
                         (rng.random(n) * (w[8:] + 1)).astype(np.int64)])
    dx = np.minimum(dx, w)
    top = 65535 * 2**15  # the blend's rows: biased codes (<= 65535) times weights (sum 2**15)
    ab = rng.integers(0, top + 1, (w.size, 2))
    ab[:8] = [[0, 0], [top, top], [top, 0], [0, top], [32768, 32767], [1, top], [top, 1],
              [2**30, 2**30 - 1]]
    data = np.stack([dx, w, ab[:, 0], ab[:, 1]], axis=1).astype(np.uint32).tobytes()
    r = subprocess.run([str(exe)], input=data, capture_output=True)
    assert r.returncode == 0 and r.stderr == b"", r.stderr.decode()
    out = np.frombuffer(r.stdout, dtype=np.int32).reshape(-1, 2).astype(np.int64)
    u = (dx << 15) // w
    assert np.array_equal(out[:, 0], u)
    assert u.min() == 0 and u.max() == 2**15  # both ends of the fraction were reached
    blend = ab[:, 0] * (2**15 - u) + ab[:, 1] * u
    assert np.array_equal(out[:, 1], ((blend + 2**29) >> 30) - 32768)
