"""The flight law in the exports: the C equals its Python twin bit for bit; the data exports
carry its parameters with their units; the integer export says why it has no law."""

import copy
import json
import logging
import re
import shutil
import struct
import subprocess

import numpy as np
import pytest
from conftest import require_tool
from scipy.io import loadmat

from surrogate.control.flight import FLIGHT_PARAM_UNITS, FlightLawParams, f32
from surrogate.control.flight_meta import MOTOR_UNITS, flight_law_of, flight_meta
from surrogate.export import export_table
from surrogate.export.writers import FORMAT_FILES
from surrogate.optimise import OptimiseConfig, demo_fits, optimise_table
from surrogate.optimise.config import GridConfig

FLAGS = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-O2", "-ffp-contract=off"]
SAN = ["-fsanitize=address,undefined", "-fno-sanitize-recover=all", "-g"]

HARNESS = r"""
#include <stdio.h>
#include <stdint.h>
#include <string.h>
#include "crossing_table.h"
int main(void)
{
    float in[7];
    crossing_flight_state s;
    crossing_flight_reset(&s);
    while (fread(in, sizeof(float), 7, stdin) == 7) {
        float torque = 1.0f;
        int32_t out[8];
        if (in[6] != 0.0f) {
            crossing_flight_reset(&s);
        }
        out[0] = crossing_flight_step(&s, in[0], in[1], in[2], in[3], in[4], in[5], &torque);
        memcpy(&out[1], &torque, 4);
        out[2] = s.airborne;
        out[3] = s.armed;
        out[4] = (int32_t)s.low_periods;
        out[5] = (int32_t)s.air_periods;
        memcpy(&out[6], &s.ground_speed_rad_s, 4);
        memcpy(&out[7], &s.candidate_rad_s, 4);
        if (fwrite(out, 4, 8, stdout) != 8) {
            return 1;
        }
    }
    return 0;
}
"""

PARAM_SETS = {
    "default": (FlightLawParams(), (6.0, 242.0, 1.2, None)),
    "short": (FlightLawParams(kp_nm_rad=20.0, kd_nm_s_rad=5.0, pitch_target_rad=-0.1,
                              kw_nm_s_rad=0.2, recover_after_s=0.01, debounce_s=0.002,
                              max_air_s=0.03), (6.0, 242.0, 1.2, 2.5)),
    "zero-durations": (FlightLawParams(recover_after_s=0.0, debounce_s=0.0, max_air_s=0.0),
                       (28.0, 240.0, 1.2, 0.6)),
    "slow-period": (FlightLawParams(control_period_s=0.0025, debounce_s=0.006,
                                    recover_after_s=0.05, max_air_s=0.2, kp_nm_rad=1.0,
                                    kd_nm_s_rad=0.3), (3.0, 120.0, 2.0, None)),
}

SPECIALS = np.array([np.nan, np.inf, -np.inf, 1e30, -1e30, 3.4028235e38, -3.4028235e38, 1e-42,
                     -0.0, 0.0])


def _table(params=None, motor=(6.0, 242.0, 1.2, None)):
    t = optimise_table(demo_fits(), OptimiseConfig(grid=GridConfig(
        vc_m_s=(3.0, 9.0, 15.0), ho_pct_wr=(25.0, 100.0))))
    if params is not None:
        t.meta["flight"] = flight_meta(params, *motor)
    return t


def _segment(rng, kind, n, law):
    """n readings of one kind of motion, (n, 6): pitch, rate, ax, az, front, rear."""
    c = law.constants
    x = np.empty((n, 6))
    x[:, 0] = rng.normal(0.0, 0.6, n)
    x[:, 1] = rng.normal(0.0, 6.0, n)
    w0 = 1.0 / law.motor.inv_w0
    base = rng.choice([rng.uniform(-400, 400), w0, -w0, 2.5 * w0, rng.uniform(0, w0)])
    x[:, 4] = base + rng.normal(0.0, 3.0, n)
    x[:, 5] = x[:, 4] + rng.normal(0.0, 1.0, n) * rng.choice([1.0, 300.0])
    if kind == "ground":
        x[:, 2], x[:, 3] = rng.normal(0.0, 2.0, n), 9.81 + rng.normal(0.0, 3.0, n)
    elif kind == "fall":
        x[:, 2], x[:, 3] = rng.normal(0.0, 0.5, n), rng.normal(0.0, 0.5, n)
    elif kind == "spike":
        x[:, 2], x[:, 3] = rng.normal(0.0, 5.0, n), rng.uniform(10.0, 80.0, n)
    else:  # readings on the thresholds, exactly and one float32 step around them
        t, ld = np.sqrt(c.takeoff2), np.sqrt(c.landing2)
        v = rng.choice([t, ld, np.nextafter(np.float32(t), np.float32(0)),
                        np.nextafter(np.float32(ld), np.float32(99))], n)
        x[:, 2], x[:, 3] = v, 0.0
        swap = rng.random(n) < 0.5
        x[swap, 2], x[swap, 3] = 0.0, v[swap]
    return x


def _sequence(law, n=10_000, seed=0):
    """(n, 7) float32 readings driven through the state machine, the last column a reset flag."""
    rng = np.random.default_rng(seed)
    parts, total = [], 0
    while total < n:
        kind = rng.choice(["ground", "fall", "spike", "threshold"], p=[0.35, 0.4, 0.1, 0.15])
        longest = max(30, int(1.2 * law.constants.max_air_periods))  # up to letting go
        m = int(rng.integers(1, longest if kind == "fall" else 30))
        parts.append(_segment(rng, kind, m, law))
        total += m
    x = np.concatenate(parts)[:n]
    mask = rng.random(x.shape) < np.array([0.02, 0.02, 0.002, 0.002, 0.02, 0.02])
    x[mask] = rng.choice(SPECIALS, int(mask.sum()))
    with np.errstate(over="ignore"):
        out = np.zeros((n, 7), np.float32)
        out[:, :6] = x.astype(np.float32)
    out[:, 6] = rng.random(n) < 0.002
    return out


def _twin(law, seq):
    rows = []
    law.reset()
    for r in seq.tolist():
        if r[6]:
            law.reset()
        on, tau = law.step(*r[:6])
        rows.append((int(on), struct.unpack("<i", struct.pack("<f", tau))[0], int(law.airborne),
                     int(law.armed), law.low_periods, law.air_periods,
                     *struct.unpack("<2i", struct.pack("<2f", law.ground_speed_rad_s,
                                                       law.candidate_rad_s))))
    return np.array(rows, dtype=np.int64)


def _build(table, d, extra=()):
    gcc = require_tool("gcc")
    export_table(table, d, ["c"])
    (d / "harness.c").write_text(HARNESS)
    exe = d / "harness"
    r = subprocess.run([gcc, *FLAGS, *extra, "-I", str(d), str(d / "harness.c"),
                        str(d / "crossing_table.c"), "-o", str(exe)], capture_output=True,
                       text=True)
    assert r.returncode == 0 and r.stderr == "", r.stderr
    return exe


def _run(exe, seq):
    r = subprocess.run([str(exe)], input=seq.tobytes(), capture_output=True)
    assert r.returncode == 0 and r.stderr == b"", r.stderr.decode()
    return np.frombuffer(r.stdout, dtype=np.int32).reshape(-1, 8).astype(np.int64)


@pytest.mark.parametrize("name", PARAM_SETS)
@pytest.mark.parametrize("extra", [[], SAN], ids=["plain", "asan-ubsan"])
def test_c_equals_the_python_twin_bit_for_bit(name, extra, tmp_path):
    params, motor = PARAM_SETS[name]
    table = _table(params, motor)
    law = flight_law_of(table)
    seq = _sequence(law, seed=len(name))
    got = _run(_build(table, tmp_path, extra), seq)
    want = _twin(law, seq)
    bad = np.flatnonzero(np.any(got != want, axis=1))
    assert bad.size == 0, (bad[:5], seq[bad[:1]], got[bad[:1]], want[bad[:1]])
    on = want[:, 0] == 1
    # the sequence drives the whole state machine: both phases, landings, lets go
    assert 0.01 < on.mean() < 0.95, on.mean()
    assert np.any(np.diff(want[:, 0]) == -1) and np.any(np.diff(want[:, 0]) == 1)
    if params.recover_after_s > 0.0:
        c = law.constants
        assert np.any(on & (want[:, 5] < c.recover_periods))
        assert np.any(on & (want[:, 5] >= c.recover_periods))


def test_fast_math_keeps_the_torque_finite_and_within_the_limits(tmp_path):
    params, motor = PARAM_SETS["short"]
    table = _table(params, motor)
    law = flight_law_of(table)
    seq = _sequence(law, seed=9)
    out = _run(_build(table, tmp_path, ["-ffast-math"]), seq)
    tau = out[:, 1].astype(np.int32).view(np.float32)
    assert np.all(np.isfinite(tau))
    assert np.all(np.abs(tau) <= np.float32(max(motor[2], motor[3])))
    assert np.all(tau[out[:, 0] == 0] == 0.0)


def test_header_declares_the_interface_and_documents_it(tmp_path):
    table = _table(FlightLawParams())
    export_table(table, tmp_path, ["c"], prefix="ecu")
    h = (tmp_path / "ecu_table.h").read_text()
    assert "} ecu_flight_state;" in h
    assert "void ecu_flight_reset(ecu_flight_state *s);" in h
    assert re.search(r"int ecu_flight_step\(ecu_flight_state \*s, float pitch_rad, float "
                     r"pitch_rate_rad_s,\s+float accel_x_m_s2, float accel_z_m_s2, float "
                     r"wheel_front_rad_s,\s+float wheel_rear_rad_s, float \*torque_nm\);", h)
    for word in ("0.001 s", "1000 Hz", "Saturation", "Non-finite", "rad/s", "m/s^2",
                 "No allocation"):
        assert word in h, word
    c = (tmp_path / "ecu_table.c").read_text()
    assert "double" not in c and "malloc" not in c and "#include <math.h>" not in c
    assert "const float ecu_flight_kp_nm_rad = 5.0f;" in c


def test_without_a_law_no_export_mentions_it():
    table = _table()
    for fmt, make in FORMAT_FILES.items():
        for name, text in make(table, "crossing").items():
            if isinstance(text, str):
                assert "flight" not in text.lower(), (fmt, name)
            else:
                assert b"flight" not in text, (fmt, name)


DOUBLE_HELPER = re.compile(r"\b(__aeabi_d\w*|__aeabi_[fil]2d|__\w+df[0-9]?)\b")


def test_cortex_m4f_build_pulls_in_no_double_helper(tmp_path):
    cc = require_tool("arm-none-eabi-gcc")
    export_table(_table(FlightLawParams()), tmp_path, ["c"])
    (tmp_path / "entry.c").write_text(
        '#include "crossing_table.h"\nvolatile float in_f = 0.1f;\nvolatile float sink;\n'
        "static crossing_flight_state st;\nvoid harness_entry(void) {\n    float t;\n"
        "    crossing_flight_reset(&st);\n"
        "    sink = (float)crossing_flight_step(&st, in_f, in_f, in_f, in_f, in_f, in_f, &t)"
        " + t;\n    for (;;) {\n    }\n}\n")
    elf = tmp_path / "m4.elf"
    r = subprocess.run([cc, *FLAGS, "-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard",
                        "-mfpu=fpv4-sp-d16", "-Wdouble-promotion", "-nostdlib",
                        "-nostartfiles", "-Wl,-e,harness_entry", "-I", str(tmp_path),
                        str(tmp_path / "entry.c"), str(tmp_path / "crossing_table.c"), "-lgcc",
                        "-o", str(elf)], capture_output=True, text=True)
    assert r.returncode == 0 and r.stderr == "", r.stderr
    nm = subprocess.run([shutil.which("arm-none-eabi-nm") or "arm-none-eabi-nm", str(elf)],
                        capture_output=True, text=True, check=True).stdout
    syms = {line.split()[-1] for line in nm.splitlines() if line.strip()}
    assert "crossing_flight_step" in syms
    assert not sorted(s for s in syms if DOUBLE_HELPER.search(s)), syms


@pytest.fixture(scope="module")
def law_table():
    return _table(*PARAM_SETS["short"])


def _expected(table):
    entry = table.meta["flight"]
    vals = {**entry["params"], **entry["motor"]}
    units = {**FLIGHT_PARAM_UNITS, **MOTOR_UNITS}
    return vals, units


def test_csv_and_json_carry_the_parameters(law_table, tmp_path):
    vals, units = _expected(law_table)
    export_table(law_table, tmp_path, ["csv", "json"])
    rows = (tmp_path / "crossing_flight.csv").read_text().splitlines()
    assert rows[0] == "name,value,unit"
    got = {r.split(",")[0]: (float(r.split(",")[1]), r.split(",")[2]) for r in rows[1:]}
    assert got == {k: (vals[k], units[k]) for k in vals}
    d = json.loads((tmp_path / "crossing_table.json").read_text())["flight_law"]
    assert {**d["params"], **d["motor"]} == vals and d["units"] == units


def test_dcm_carries_the_parameters(law_table, tmp_path):
    vals, units = _expected(law_table)
    export_table(law_table, tmp_path, ["dcm"], prefix="xing")
    got, name = {}, None
    for line in (tmp_path / "xing_table.dcm").read_text().splitlines():
        tok = line.split()
        if tok[:1] == ["FESTWERT"] and tok[1].startswith("xing_flight_"):
            name = tok[1].removeprefix("xing_flight_")
        elif name and tok[:1] == ["EINHEIT_W"]:
            unit = line.split('"')[1]
        elif name and tok[:1] == ["WERT"]:
            got[name] = (float(tok[1]), unit)
            name = None
    assert got == {k: (float(f"{v:.9g}"), units[k]) for k, v in vals.items()}


def test_a2l_describes_the_parameters(law_table, tmp_path):
    from pya2l.a2lparser import A2LParser
    from pya2l.api.inspect import Characteristic

    logging.getLogger("pya2l").setLevel(logging.WARNING)
    vals, units = _expected(law_table)
    export_table(law_table, tmp_path, ["a2l"])
    db = A2LParser().parse(str(tmp_path / "crossing_table.a2l"), in_memory=True)
    for k in vals:
        c = Characteristic(db.session, f"crossing_flight_{k}")
        assert c.type == "VALUE" and c.readOnly
        assert c.deposit.fncValues.data_type == "FLOAT32_IEEE"
        assert c.compuMethod.unit == units[k]
        assert c.symbolLink.symbolLink == f"crossing_flight_{k}"


def test_mat_carries_the_parameters_and_octave_reads_them(law_table, tmp_path):
    vals, units = _expected(law_table)
    export_table(law_table, tmp_path, ["mat"])
    m = loadmat(tmp_path / "crossing_table.mat", squeeze_me=True)
    fl, fu = m["flight_law"].item(), m["flight_law_units"].item()
    names = m["flight_law"].dtype.names
    assert {n: float(fl[i]) for i, n in enumerate(names)} == vals
    assert {n: str(fu[i]) for i, n in enumerate(m["flight_law_units"].dtype.names)} == units
    octave = require_tool("octave-cli")
    r = subprocess.run([octave, "--norc", "--quiet", "--eval",
                        "S = load('crossing_table.mat'); printf('%.17g %s\\n', "
                        "S.flight_law.kp_nm_rad, S.flight_law_units.kd_nm_s_rad);"],
                       cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    out = r.stdout.split()
    assert float(out[0]) == vals["kp_nm_rad"] and out[1:] == ["N", "m", "s/rad"]


def test_integer_export_states_why_it_has_no_law(law_table, tmp_path):
    export_table(law_table, tmp_path, ["cint"])
    h = (tmp_path / "crossing_table_int.h").read_text()
    assert "Flight law: not in this integer-only export" in h
    assert "crossing_flight_step" in h
    assert "flight_step" not in (tmp_path / "crossing_table_int.c").read_text()
    bare = copy.deepcopy(law_table)
    del bare.meta["flight"]
    assert "Flight law" not in FORMAT_FILES["cint"](bare)["crossing_table_int.h"]


def test_the_c_constants_are_the_twins(law_table, tmp_path):
    export_table(law_table, tmp_path, ["c"])
    c = (tmp_path / "crossing_table.c").read_text()
    k = flight_law_of(law_table).constants
    for name in ("kp", "kd", "neg_kw", "slope", "takeoff2", "neg_brake"):
        m = re.search(rf"static const float crossing_fl_{name} = ([^;]+)f;", c)
        assert f32(float(m.group(1))) == getattr(k, name), name


def test_a2l_takes_the_parameters_addresses_from_the_firmware(law_table, tmp_path):
    from surrogate.export.a2l import a2l_text, elf_addresses

    cc = require_tool("arm-none-eabi-gcc")
    export_table(law_table, tmp_path, ["c", "cint"])
    (tmp_path / "entry.c").write_text(
        '#include "crossing_table.h"\n#include "crossing_table_int.h"\n'
        "volatile float sink;\nvolatile int32_t sink_q;\n"
        "void harness_entry(void) {\n    sink = crossing_cav(1.0f, 1.0f);\n"
        "    sink_q = crossing_cav_int(1, 1);\n    for (;;) {\n    }\n}\n")
    elf = tmp_path / "fw.elf"
    r = subprocess.run([cc, "-std=c99", "-O2", "-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard",
                        "-mfpu=fpv4-sp-d16", "-nostdlib", "-nostartfiles",
                        "-Wl,-e,harness_entry", "-I", str(tmp_path), str(tmp_path / "entry.c"),
                        str(tmp_path / "crossing_table.c"),
                        str(tmp_path / "crossing_table_int.c"), "-lgcc", "-o", str(elf)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    syms = elf_addresses(elf)
    text = a2l_text(law_table, "crossing", syms)
    for k in FLIGHT_PARAM_UNITS:
        sym = f"crossing_flight_{k}"
        assert syms[sym].size_bytes == 4
        assert f"{sym} \"flight law {k}\" VALUE 0x{syms[sym].address:X} " in text
