"""MDF4 logs of the first verification points, table and baseline, read back."""

from __future__ import annotations

import subprocess
import sys
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from asammdf import MDF

from surrogate.errors import InputError
from surrogate.optimise import OptimiseConfig, demo_fits, optimise_table
from surrogate.optimise.config import GridConfig
from surrogate.stages import verify_closed_loop
from surrogate.verify import VerifyOptions
from surrogate.verify.core import _cav_max

CFG = OptimiseConfig(grid=GridConfig(vc_m_s=(3.0, 9.0, 15.0), ho_pct_wr=(25.0, 100.0)))


def fake_simulate(trial, config):
    """Stand-in for the verification's own trials (the MDF4 runs are real)."""
    return {"status": "ok", "crossed": True, "dxw_exceeds_limit": False, "tipped_over": False,
            "delta_ec_j": trial["vc_m_s"], "pitch_rate_t2_rad_s": 1.0, "cdwo_s": 0.01,
            "dxw_max_m": 0.01}


def _props(mdf) -> dict:
    root = ET.fromstring(mdf.header.comment)
    return {tree.get("name"): {e.get("name"): e.text or "" for e in tree.iter("e")}
            for tree in root.iter("tree")}


def test_mdf_points_writes_two_files_per_point(tmp_path):
    table = optimise_table(demo_fits(), CFG)
    out = tmp_path / "verify.csv"
    report = verify_closed_loop(table, VerifyOptions(points=3, seed=1, mdf_points=2), out=out,
                                simulate=fake_simulate, progress=False)
    files = sorted(p.name for p in (tmp_path / "mdf").iterdir())
    assert files == ["point000_baseline.mf4", "point000_table.mf4",
                     "point001_baseline.mf4", "point001_table.mf4"]
    cav_max = _cav_max(table)
    for k in range(2):
        point = report.points.iloc[k]
        for arm in ("table", "baseline"):
            with MDF(tmp_path / "mdf" / f"point{k:03d}_{arm}.mf4") as mdf:
                props = _props(mdf)
                assert props["trial"]["arm"] == arm and props["trial"]["point"] == str(k)
                assert float(props["factors"]["vc_m_s"]) == point["vc_m_s"]
                assert float(props["factors"]["ho_m"]) == point["ho_m"]
                t = mdf.get("chassis_x").timestamps
                assert t.size > 100 and np.all(np.diff(t) > 0)
                cav = mdf.get("front_damping")
                assert cav.unit == "Ns/mm" and cav.samples[0] == pytest.approx(cav_max)
                if arm == "baseline":
                    assert np.all(cav.samples == pytest.approx(cav_max))
    # a smaller set replaces the larger one
    verify_closed_loop(table, VerifyOptions(points=3, seed=1, mdf_points=1),
                       out=tmp_path / "verify.csv", simulate=fake_simulate, progress=False)
    assert sorted(p.name for p in (tmp_path / "mdf").iterdir()) == [
        "point000_baseline.mf4", "point000_table.mf4"]


def test_mdf_points_needs_out():
    table = optimise_table(demo_fits(), CFG)
    with pytest.raises(InputError, match="--mdf-points needs --out"):
        verify_closed_loop(table, VerifyOptions(points=3, mdf_points=1),
                           simulate=fake_simulate)


def test_cli_refuses_mdf_points_without_out(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "surrogate", "verify", str(tmp_path / "t.csv"),
                           "--mdf-points", "2"], capture_output=True, text=True)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    lines = [ln for ln in proc.stderr.splitlines() if not ln.startswith("pybullet build")]
    assert len(lines) == 1 and "--mdf-points needs --out" in lines[0]
