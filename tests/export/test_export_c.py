"""The C export compiles cleanly, runs clean under sanitizers and matches the reference."""

import re
import shutil
import subprocess

import numpy as np
import pytest

from surrogate.export import export_table, lookup, quantise

FLAGS = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic"]
SAN = ["-fsanitize=address,undefined", "-fno-sanitize-recover=all", "-g"]

HARNESS = r"""
#include <stdio.h>
#include "PREFIX_table.h"
int main(void)
{
    float in[2];
    while (fread(in, sizeof(float), 2, stdin) == 2) {
        float out[4];
        out[0] = PREFIX_cav(in[0], in[1]);
        out[1] = PREFIX_tau(in[0], in[1]);
        out[2] = PREFIX_cav_fixed(in[0], in[1]);
        out[3] = PREFIX_tau_fixed(in[0], in[1]);
        if (fwrite(out, sizeof(float), 4, stdout) != 4) {
            return 1;
        }
    }
    return 0;
}
"""

pytestmark = pytest.mark.skipif(shutil.which("gcc") is None, reason="gcc not installed")


def _points(table, n=10000, seed=0):
    rng = np.random.default_rng(seed)
    vb, hb = table.vc_m_s, table.ho_m
    vc = rng.uniform(vb[0] - 3, vb[-1] + 3, n)
    ho = rng.uniform(hb[0] - 0.02, hb[-1] + 0.02, n)
    k = n // 10
    vc[:k] = rng.choice(vb, k)  # exactly on breakpoints
    ho[k:2 * k] = rng.choice(hb, k)
    specials = np.array([np.nan, np.inf, -np.inf, 1e30, -1e30, 0.0, -0.0])
    m = 2 * k
    for s in specials:
        vc[m], ho[m] = s, 0.05
        vc[m + 1], ho[m + 1] = 9.0, s
        vc[m + 2], ho[m + 2] = s, s
        m += 3
    idx = rng.choice(n, 60, replace=False)
    vc[idx[:30]] = np.nan
    ho[idx[30:]] = -np.inf
    vc, ho = vc.astype(np.float32), ho.astype(np.float32)
    # every kind of non-finite bit pattern: quiet and signalling NaN with payloads, both signs
    pats = np.array([0x7FC00000, 0xFFC00000, 0x7F800001, 0xFF800001, 0x7FFFFFFF, 0xFFFFFFFF,
                     0x7FA00000, 0x7F800000, 0xFF800000], dtype=np.uint32).view(np.float32)
    vc[m:m + pats.size] = pats
    ho[m + pats.size:m + 2 * pats.size] = pats
    return vc, ho


def _build(table, tmp_path, prefix, extra):
    export_table(table, tmp_path, ["c"], prefix=prefix)
    (tmp_path / "harness.c").write_text(HARNESS.replace("PREFIX", prefix))
    exe = tmp_path / "harness"
    cmd = ["gcc", *FLAGS, *extra, "-O2", "-I", str(tmp_path), str(tmp_path / "harness.c"),
           str(tmp_path / f"{prefix}_table.c"), "-o", str(exe)]  # no libm needed
    r = subprocess.run(cmd, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert r.stderr == "", r.stderr  # not even a warning
    return exe


def _run(exe, vc, ho):
    data = np.stack([vc, ho], axis=1).astype(np.float32).tobytes()
    r = subprocess.run([str(exe)], input=data, capture_output=True)
    assert r.returncode == 0, r.stderr.decode()
    assert r.stderr == b"", r.stderr.decode()
    return np.frombuffer(r.stdout, dtype=np.float32).reshape(-1, 4).astype(float)


@pytest.mark.parametrize("extra", [[], SAN, ["-ffast-math"], ["-Ofast", *SAN]],
                         ids=["plain", "asan-ubsan", "fast-math", "ofast-asan-ubsan"])
def test_c_export_matches_reference(paper_table, tmp_path, extra):
    """NaN, +-inf and out-of-range inputs give the fallback, with and without -ffast-math."""
    prefix = "crossing" if not extra else "ecu_xing"
    exe = _build(paper_table, tmp_path, prefix, extra)
    vc, ho = _points(paper_table)
    out = _run(exe, vc, ho)
    assert out.shape == (vc.size, 4)
    assert np.all(np.isfinite(out))
    t = paper_table
    meta_fb = t.meta["fallback"]
    for k, col, fb in ((0, "cav_ns_mm", meta_fb["cav_ns_mm"]), (1, "tau_nm", meta_fb["tau_nm"])):
        z = t.grid(col).astype(float)
        with np.errstate(invalid="ignore"):  # signalling NaNs become quiet ones
            ref = lookup(z, t.vc_m_s, t.ho_m, vc.astype(float), ho.astype(float), fb)
        err = np.abs(out[:, k] - ref) / np.maximum(np.abs(ref), 1e-6 * np.abs(z).max())
        assert err.max() <= 1e-5, (col, err.max())
        qt = quantise(z)
        fixed_err = np.abs(out[:, k + 2] - ref)
        assert fixed_err.max() <= qt.lookup_bound, (col, fixed_err.max(), qt.lookup_bound)
    bad = ~(np.isfinite(vc) & np.isfinite(ho))
    assert bad.sum() >= 30
    assert np.all(out[bad, 0] == np.float32(meta_fb["cav_ns_mm"]))
    assert np.all(out[bad, 1] == np.float32(meta_fb["tau_nm"]))


def test_header_states_fixed_point_error(paper_table, tmp_path):
    export_table(paper_table, tmp_path, ["c"])
    h = (tmp_path / "crossing_table.h").read_text()
    assert "CROSSING_CAV_FIXED_MAX_ERROR" in h and "CROSSING_TAU_FIXED_MAX_ERROR" in h
    assert "float crossing_cav(float vc_m_s, float ho_m);" in h
    assert "float crossing_tau(float vc_m_s, float ho_m);" in h


def test_prefix_must_be_identifier(paper_table, tmp_path):
    from surrogate.errors import InputError

    with pytest.raises(InputError, match="prefix"):
        export_table(paper_table, tmp_path / "x", ["c"], prefix="9bad-name")
    assert not (tmp_path / "x").exists()


def test_every_lookup_takes_speed_then_height(paper_table):
    """Every C lookup takes ``(vc_m_s, ho_m)`` (integer: ``(vc_q, ho_q)``) in that order."""
    from surrogate.export import FORMAT_FILES

    protos = []
    for fmt in ("c", "cint"):
        for name, text in FORMAT_FILES[fmt](paper_table, "crossing").items():
            if name.endswith(".h"):
                protos += re.findall(r"^\w[\w ]* crossing_\w+\(([^)]*)\);", text, re.M)
    assert len(protos) == 8, protos
    for args in protos:
        assert re.fullmatch(r"(float|int32_t) vc_(m_s|q), (float|int32_t) ho_(m|q)", args), args
