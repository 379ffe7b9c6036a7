"""MDF4 logs of a trial: written with asammdf, read back channel by channel."""

from __future__ import annotations

import subprocess
import sys
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from asammdf import MDF

from surrogate.cli import main
from surrogate.errors import InputError
from surrogate.sim import simulate
from surrogate.sim.mdf import (
    CHANNELS,
    DERIVED_CHANNELS,
    FLAG_FIELDS,
    MASTER_NAME,
    require_asammdf,
    write_mdf,
)


@pytest.fixture(scope="module")
def result():
    return simulate(0.0186, 6.0, 1.6, 0.5)


@pytest.fixture(scope="module")
def written(result, tmp_path_factory):
    path = tmp_path_factory.mktemp("mdf") / "trial.mf4"
    write_mdf(result.trajectory, path, result.row, properties={"note": "a test"})
    mdf = MDF(path)
    yield mdf
    mdf.close()


def _properties(mdf) -> dict:
    root = ET.fromstring(mdf.header.comment)
    return {tree.get("name"): {e.get("name"): e.text or "" for e in tree.iter("e")}
            for tree in root.iter("tree")}


def test_every_channel_has_its_name_and_unit(written):
    got = {ch.name: ch.unit for group in written.groups for ch in group.channels}
    want = {MASTER_NAME: "s", **{name: unit for name, unit, _doc in CHANNELS.values()},
            **{name: unit for name, unit, _fn, _doc in DERIVED_CHANNELS}}
    assert got == want
    assert len(written.groups) == 1  # one master for all
    assert {"m", "m/s", "rad", "rad/s", "N", "N m", "s", "Ns/mm", "deg"} <= set(got.values())


def test_samples_and_timestamps_equal_the_trajectory(written, result):
    traj = result.trajectory
    t = traj["t"]
    assert np.unique(np.round(np.diff(t), 9)).size > 1  # the steps are not uniform
    for field, (name, _unit, _doc) in CHANNELS.items():
        sig = written.get(name)
        assert sig.samples.size == traj.data.shape[0], name
        assert np.array_equal(sig.timestamps, t), name
        if field in FLAG_FIELDS:
            assert sig.samples.dtype == np.uint8
            assert np.array_equal(sig.samples, traj[field]), name  # 0/1 exactly
        else:
            assert np.array_equal(sig.samples, traj[field]), name
    pitch = written.get("pitch")
    assert np.array_equal(pitch.samples, -np.degrees(traj["theta"]))
    assert written.get("chassis_pitch_joint").unit == "rad"
    assert written.get("front_damping").samples[-1] == pytest.approx(1.6)


def test_the_header_carries_factors_and_metrics(written, result):
    props = _properties(written)
    assert props["factors"] == {"ho_m": "0.0186", "vc_m_s": "6.0", "cav_ns_mm": "1.6",
                                "tau_nm": "0.5"}
    assert props["trial"] == {"note": "a test"}
    metrics = props["metrics"]
    assert metrics["status"] == result.row["status"] == "ok"
    assert float(metrics["t2_s"]) == result.row["t2_s"]
    assert float(metrics["delta_ec_j"]) == result.row["delta_ec_j"]
    assert "ho_m" not in metrics


def test_cli_writes_a_readable_file(tmp_path, capsys):
    path = tmp_path / "run.mf4"
    assert main(["simulate", "--ho", "0.25wr", "--vc", "6", "--cav", "1.6", "--json",
                 "--mdf", str(path)]) == 0
    assert capsys.readouterr().out.count("\n") == 1  # stdout stays one JSON object
    with MDF(path) as mdf:
        x = mdf.get("chassis_x")
        assert x.unit == "m" and x.samples.size > 1000
        assert _properties(mdf)["factors"]["tau_nm"] == "hold-speed"
    assert [p.name for p in tmp_path.iterdir()] == ["run.mf4"]


@pytest.mark.parametrize("name, words", [
    ("missing/trial.mf4", ["--mdf", "does not exist"]),
    ("trial.csv", ["--mdf", ".mf4"]),
    ("adir.mf4", ["--mdf", "is a directory"]),
    ("a" * 300 + ".mf4", ["--mdf", "shorter name"]),
], ids=["missing-directory", "not-mf4", "a-directory", "name-too-long"])
def test_cli_refuses_a_bad_path(tmp_path, name, words):
    (tmp_path / "adir.mf4").mkdir()
    proc = subprocess.run([sys.executable, "-m", "surrogate", "simulate", "--ho", "0.25wr",
                           "--vc", "6", "--cav", "1.6", "--mdf", str(tmp_path / name)],
                          capture_output=True, text=True)
    assert proc.returncode == 2
    lines = [ln for ln in proc.stderr.splitlines() if not ln.startswith("pybullet build")]
    assert len(lines) == 1 and lines[0].startswith("surrogate: error: "), proc.stderr
    assert proc.stdout == ""
    for w in words:
        assert w in lines[0]
    assert [p.name for p in tmp_path.iterdir()] == ["adir.mf4"]  # nothing half-written


def test_a_failed_write_leaves_nothing(result, tmp_path, monkeypatch):
    import errno
    import os

    def full(*_args):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr("surrogate._atomic.os.replace", full)  # the disk fills at the move
    with pytest.raises(InputError, match="'.*trial.mf4'.*disk is full"):
        write_mdf(result.trajectory, tmp_path / "trial.mf4", result.row)
    assert list(tmp_path.iterdir()) == []


def test_without_asammdf_the_error_is_one_line(monkeypatch):
    monkeypatch.setitem(sys.modules, "asammdf", None)  # import asammdf now fails
    with pytest.raises(InputError, match=r"--mdf needs the package asammdf.*surrogate\[mdf\]"):
        require_asammdf("--mdf")
