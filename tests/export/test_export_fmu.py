"""The FMU: FMPy validates it, and stepped through FMPy its outputs are the Python lookup's and
the Python flight law's, float32 for float32."""

import subprocess
import zipfile
from pathlib import Path

import fmpy
import numpy as np
import pytest
from conftest import require_tool
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu
from test_export_flight import PARAM_SETS, _sequence, _table

from surrogate.control import TableLookup
from surrogate.control.flight_meta import flight_law_of
from surrogate.errors import InputError
from surrogate.export import export_table
from surrogate.export import fmu as fmu_mod

N_POINTS = 1000


@pytest.fixture(scope="module")
def law_table():
    return _table(*PARAM_SETS["short"])


def _export(table, d, prefix="crossing"):
    (path,) = export_table(table, d, ["fmu"], prefix=prefix)
    assert path == Path(d) / f"{prefix}.fmu"
    return path


class _Slave:
    """An instantiated, initialised co-simulation instance of the FMU at ``path``."""

    def __init__(self, path, tmp):
        self.md = fmpy.read_model_description(str(path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.fmu = FMU2Slave(guid=self.md.guid,
                             modelIdentifier=self.md.coSimulation.modelIdentifier,
                             unzipDirectory=fmpy.extract(str(path), str(tmp / "unzipped")),
                             instanceName="controller")
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


def _points(table, n=N_POINTS, seed=3):
    """(n, 2) speeds and heights inside the table, beyond it on both sides, and non-finite."""
    rng = np.random.default_rng(seed)
    v0, v1, h0, h1 = table.vc_m_s[0], table.vc_m_s[-1], table.ho_m[0], table.ho_m[-1]
    vc = rng.uniform(v0 - 0.5 * (v1 - v0), v1 + 0.5 * (v1 - v0), n)
    ho = rng.uniform(h0 - 0.5 * (h1 - h0), h1 + 0.5 * (h1 - h0), n)
    vc[:20], ho[20:40] = np.nan, np.nan  # a non-finite input in either coordinate
    vc[40:50], ho[50:60] = np.inf, -np.inf
    vc[60:70], ho[70:80] = 1e300, -1e300  # beyond single precision: +-inf in the C
    vc[80:90] = table.vc_m_s[rng.integers(0, table.vc_m_s.size, 10)]  # on the breakpoints
    ho[90:100] = table.ho_m[rng.integers(0, table.ho_m.size, 10)]
    return np.column_stack([vc, ho])


@pytest.mark.parametrize("with_law", [False, True], ids=["lookups", "with-law"])
def test_fmpy_finds_no_problem(with_law, paper_table, law_table, tmp_path):
    path = _export(law_table if with_law else paper_table, tmp_path)
    assert validate_fmu(str(path)) == []
    md = fmpy.read_model_description(str(path), validate=True)
    assert md.fmiVersion == "2.0" and md.coSimulation.modelIdentifier == "crossing"
    units = {v.name: v.unit for v in md.modelVariables}
    assert units["vc_m_s"] == "m/s" and units["ho_m"] == "m" and units["cav_ns_mm"] == "N.s/mm"
    assert all(v.description for v in md.modelVariables)
    flight = {"flight_active", "flight_torque_nm", "pitch_rad", "wheel_rear_rad_s"}
    assert flight <= set(units) if with_law else not flight & set(units)
    names = zipfile.ZipFile(path).namelist()
    assert {"modelDescription.xml", "sources/crossing_table.c", "sources/crossing_table.h",
            "sources/crossing_fmi2.c", "binaries/linux64/crossing.so"} == set(names)


def test_outputs_equal_the_python_lookup_at_1000_points(paper_table, tmp_path):
    look = TableLookup(paper_table)
    s = _Slave(_export(paper_table, tmp_path), tmp_path)
    vr = s.vr
    pts = _points(paper_table)
    got, want = [], []
    for k, (vc, ho) in enumerate(pts.tolist()):
        s.fmu.setReal([vr["vc_m_s"], vr["ho_m"]], [vc, ho])
        s.fmu.doStep(currentCommunicationPoint=0.01 * k, communicationStepSize=0.01)
        cav, tau = s.fmu.getReal([vr["cav_ns_mm"], vr["tau_nm"]])
        (pol,) = s.fmu.getInteger([vr["policy"]])
        got.append((cav, tau, pol))
        with np.errstate(over="ignore"):  # 1e300 is +-inf in single precision
            want.append((look.cav_ns_mm(vc, ho), look.tau_nm(vc, ho), look.policy(vc, ho)))
    s.close()
    got, want = np.array(got), np.array(want)
    bad = np.flatnonzero(np.any(got != want, axis=1))
    assert bad.size == 0, (pts[bad[:3]], got[bad[:3]], want[bad[:3]])
    # the points reach the fallback, both policies and the clamped edges
    assert np.all(got[:20, 0] == look.cav_fallback) and set(got[:, 2]) == {0, 1}
    assert np.unique(got[:, 0]).size > 200 and np.unique(got[:, 1]).size > 200


def test_flight_outputs_equal_the_python_law(law_table, tmp_path):
    law = flight_law_of(law_table)
    period = law.params.control_period_s
    seq = _sequence(law, n=3000, seed=11).astype(np.float64)
    s = _Slave(_export(law_table, tmp_path), tmp_path)
    assert s.md.defaultExperiment.stepSize == repr(period)
    sensors = [s.vr[n] for n in ("pitch_rad", "pitch_rate_rad_s", "accel_x_m_s2",
                                 "accel_z_m_s2", "wheel_front_rad_s", "wheel_rear_rad_s")]
    law.reset()
    got, want = [], []
    for k, row in enumerate(seq[:, :6].tolist()):
        s.fmu.setReal(sensors, row)
        s.fmu.doStep(currentCommunicationPoint=k * period, communicationStepSize=period)
        got.append((s.fmu.getBoolean([s.vr["flight_active"]])[0],
                    s.fmu.getReal([s.vr["flight_torque_nm"]])[0]))
        on, tau = law.step(*row)
        want.append((int(on), tau))
    s.close()
    got, want = np.array(got, float), np.array(want, float)
    bad = np.flatnonzero(np.any(got != want, axis=1))
    assert bad.size == 0, (bad[:3], seq[bad[:1]], got[bad[:3]], want[bad[:3]])
    assert 0.01 < got[:, 0].mean() < 0.95 and np.any(got[:, 1] != 0.0)


def test_a_step_of_whole_periods_steps_the_law_that_often(law_table, tmp_path, capsys):
    law = flight_law_of(law_table)
    p, n = law.params.control_period_s, law.constants.debounce_periods
    assert n >= 2
    s = _Slave(_export(law_table, tmp_path), tmp_path)
    s.fmu.setReal([s.vr["accel_x_m_s2"], s.vr["accel_z_m_s2"]], [0.0, 0.0])  # falling
    s.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=(n - 1) * p)
    assert s.fmu.getBoolean([s.vr["flight_active"]]) == [0]  # one period short of take-off
    s.fmu.doStep(currentCommunicationPoint=(n - 1) * p, communicationStepSize=p)
    assert s.fmu.getBoolean([s.vr["flight_active"]]) == [1]
    with pytest.raises(Exception, match=r"fmi2DoStep failed with status 3"):
        s.fmu.doStep(currentCommunicationPoint=n * p, communicationStepSize=0.4 * p)
    assert "the step must be a whole number of control periods" in capsys.readouterr().out
    s.close()


def test_simulate_fmu_runs_it(law_table, tmp_path):
    path = _export(law_table, tmp_path)
    res = fmpy.simulate_fmu(str(path), stop_time=0.05, output=["cav_ns_mm", "flight_active"],
                            start_values={"vc_m_s": 9.0, "ho_m": 0.05, "accel_z_m_s2": 9.81})
    look = TableLookup(law_table)
    assert np.all(res["cav_ns_mm"] == look.cav_ns_mm(9.0, 0.05))
    assert not np.any(res["flight_active"])


def test_the_interface_matches_the_standards_prototypes(law_table, tmp_path):
    gcc = require_tool("gcc")
    headers = Path(fmpy.__file__).parent / "c-code"
    with zipfile.ZipFile(_export(law_table, tmp_path, prefix="ecu")) as z:
        z.extractall(tmp_path / "x")
    src = tmp_path / "x" / "sources"
    for include in ([], ["-include", "fmi2Functions.h"]):
        r = subprocess.run([gcc, "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-c",
                            "-I", str(headers), "-I", str(src), *include,
                            str(src / "ecu_fmi2.c"), "-o", str(tmp_path / "glue.o")],
                           capture_output=True, text=True)
        assert r.returncode == 0 and r.stderr == "", r.stderr
    nm = subprocess.run(["nm", "-D", "--defined-only", str(tmp_path / "x/binaries/linux64/ecu.so")],
                        capture_output=True, text=True, check=True).stdout
    exported = {line.split()[-1] for line in nm.splitlines()}
    assert {"fmi2Instantiate", "fmi2DoStep", "fmi2GetReal", "fmi2GetBoolean",
            "fmi2GetStringStatus"} <= exported
    assert not {n for n in exported if n.startswith("ecu_")}  # the table stays inside


def test_the_guid_follows_the_table(paper_table, law_table, tmp_path):
    a = fmpy.read_model_description(str(_export(paper_table, tmp_path / "a"))).guid
    b = fmpy.read_model_description(str(_export(paper_table, tmp_path / "b"))).guid
    c = fmpy.read_model_description(str(_export(law_table, tmp_path / "c"))).guid
    assert a == b != c


def test_no_compiler_is_one_line(paper_table, tmp_path, monkeypatch):
    monkeypatch.setattr(fmu_mod, "find_compiler", lambda: None)
    with pytest.raises(InputError, match=r"needs a C compiler .*set CC$"):
        export_table(paper_table, tmp_path / "out", ["fmu"])
    assert not (tmp_path / "out").exists()


def test_a_broken_compiler_is_one_line(paper_table, tmp_path, monkeypatch):
    monkeypatch.setenv("CC", "false")
    with pytest.raises(InputError, match=r"did not compile with .*false \(exit 1"):
        export_table(paper_table, tmp_path / "out", ["fmu"])


def test_the_command_line_writes_it_and_refuses_in_one_line(law_table, tmp_path, capsys,
                                                           monkeypatch):
    from surrogate.cli import main

    path, _ = law_table.to_csv(tmp_path / "t.csv")
    assert main(["export", str(path), "--format", "fmu", "--prefix", "ecu", "--out",
                 str(tmp_path / "o")]) == 0
    fmu = tmp_path / "o" / "ecu.fmu"
    assert validate_fmu(str(fmu)) == []
    md = fmpy.read_model_description(str(fmu))
    assert "flight_torque_nm" in {v.name for v in md.modelVariables}  # the sidecar's law
    capsys.readouterr()
    monkeypatch.setattr(fmu_mod, "find_compiler", lambda: None)
    assert main(["export", str(path), "--format", "fmu", "--out", str(tmp_path / "p")]) == 2
    err = capsys.readouterr().err
    assert "needs a C compiler" in err and len(err.strip().splitlines()) == 1
