"""Damaged stores and full disks: one line, exit 2, and a dataset set that is all or nothing."""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import sqlite3
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

import surrogate._atomic as atomic
from surrogate.cli import main
from surrogate.doe import TrialStore, write_dataset
from surrogate.doe.dataset import sidecar_path
from surrogate.errors import InputError

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
FAKE = "doe_fake_sim:fake_row"


def design_file(tmp_path, vc="[3, 6, 9]"):
    path = tmp_path / "d.toml"
    path.write_text(f'[design]\nmethod = "factorial"\n[factors]\nho_wr = [0.25]\n'
                    f'vc_m_s = {vc}\ncav_ns_mm = [0.4]\n')
    return path


def doe(tmp_path, capsys, *extra, vc="[3, 6, 9]"):
    argv = ["doe", str(design_file(tmp_path, vc)), "--out", str(tmp_path / "c.csv"),
            "--jobs", "1", "--trial-function", FAKE, "--quiet", *extra]
    rc = main(argv)
    return rc, capsys.readouterr()


def one_line(rc, cap, *words):
    assert rc == 2, cap
    err = cap.err.strip()
    assert err.count("\n") == 0 and "Traceback" not in cap.err, err
    for w in words:
        assert w in err, err
    return err


def consistent(csv_path: Path) -> bool:
    meta = json.loads(sidecar_path(csv_path).read_text())
    return meta["csv_sha256"] == hashlib.sha256(csv_path.read_bytes()).hexdigest()


def test_garbage_past_the_store_header_is_one_line(tmp_path, capsys):
    rc, _ = doe(tmp_path, capsys)
    assert rc == 0
    store = tmp_path / "c.sqlite"
    with sqlite3.connect(store) as db:  # fold the WAL into the main file
        db.execute("PRAGMA wal_checkpoint(TRUNCATE)")
    blob = bytearray(store.read_bytes())
    assert len(blob) >= 3 * 4096  # schema page, then the trials and their index
    blob[4096:8192] = bytes((i * 151 + 7) % 256 for i in range(4096))
    store.write_bytes(bytes(blob))
    for name in ("c.sqlite-wal", "c.sqlite-shm"):
        (tmp_path / name).unlink(missing_ok=True)
    rc, cap = doe(tmp_path, capsys)
    one_line(rc, cap, "c.sqlite", "--store")


def test_a_stored_row_that_is_not_json_is_one_line(tmp_path, capsys):
    rc, _ = doe(tmp_path, capsys)
    assert rc == 0
    with sqlite3.connect(tmp_path / "c.sqlite") as db:
        db.execute("UPDATE trials SET row = 'not json {' WHERE rowid = 1")
    rc, cap = doe(tmp_path, capsys)
    one_line(rc, cap, "not a JSON object", "--store")
    with sqlite3.connect(tmp_path / "c.sqlite") as db:
        db.execute("UPDATE trials SET row = '[1, 2]' WHERE rowid = 1")
    rc, cap = doe(tmp_path, capsys)
    one_line(rc, cap, "not a JSON object")


def test_disk_full_in_the_store_mid_campaign_is_one_line(tmp_path, capsys, monkeypatch):
    calls = []
    real = TrialStore._put

    def put(self, *args):
        calls.append(1)
        if len(calls) == 2:
            raise sqlite3.OperationalError("database or disk is full")
        return real(self, *args)

    monkeypatch.setattr(TrialStore, "_put", put)
    rc, cap = doe(tmp_path, capsys)
    one_line(rc, cap, "disk", "free disk space")
    assert not (tmp_path / "c.csv").exists()
    monkeypatch.setattr(TrialStore, "_put", real)
    with TrialStore(tmp_path / "c.sqlite") as s:  # the trial finished before is kept
        assert len(s) == 1


def test_disk_full_writing_the_sidecar_keeps_the_old_dataset_set(tmp_path, capsys, monkeypatch):
    rc, _ = doe(tmp_path, capsys, vc="[3, 6]")
    assert rc == 0
    csv_path = tmp_path / "c.csv"
    before = (csv_path.read_bytes(), sidecar_path(csv_path).read_bytes())
    real = atomic._write_tmp

    def full(path, data):
        if path.suffix == ".json":
            raise OSError(28, "No space left on device")
        return real(path, data)

    monkeypatch.setattr(atomic, "_write_tmp", full)
    rc, cap = doe(tmp_path, capsys, vc="[3, 6, 9]")
    err = one_line(rc, cap, "disk is full", "c.json")
    assert ".tmp" not in err
    assert (csv_path.read_bytes(), sidecar_path(csv_path).read_bytes()) == before
    assert consistent(csv_path)
    assert not [p for p in tmp_path.iterdir() if atomic.is_temporary(p)]


def _rows(n):
    from surrogate.sim.columns import DATASET_COLUMNS

    rows = []
    for i in range(n):
        r = dict.fromkeys(DATASET_COLUMNS, 0.1 + i)
        r.update(status="ok", message="m" * 50, torque_policy="hold-speed")
        rows.append(r)
    return rows


#: Writes a small dataset set, then one too large for the file system of DIR;
#: prints a JSON verdict.
SCRIPT = textwrap.dedent("""
    import hashlib, json, resource, signal, sys
    from pathlib import Path
    sys.path.insert(0, sys.argv[2])
    from test_doe_hardening import _rows
    from surrogate.doe import write_dataset
    from surrogate.doe.dataset import sidecar_path
    from surrogate.errors import InputError
    d = Path(sys.argv[1])
    out = d / "data.csv"
    write_dataset(out, _rows(5), {"run": "old"})
    before = (out.read_bytes(), sidecar_path(out).read_bytes())
    if sys.argv[3] == "rlimit":
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (64 * 1024, 64 * 1024))
    try:
        write_dataset(out, _rows(3000), {"run": "new"})
        verdict = {"error": None}
    except InputError as exc:
        verdict = {"error": str(exc)}
    after = (out.read_bytes(), sidecar_path(out).read_bytes())
    meta = json.loads(after[1])
    verdict.update(
        unchanged=after == before,
        consistent=meta["csv_sha256"] == hashlib.sha256(after[0]).hexdigest(),
        leftovers=sorted(p.name for p in d.iterdir() if p.name.endswith(".tmp")),
    )
    print(json.dumps(verdict))
""")


def _verdict(proc):
    assert proc.returncode == 0, proc.stderr
    v = json.loads(proc.stdout.strip().splitlines()[-1])
    assert v["error"] is not None and "disk is full" in v["error"] and "\n" not in v["error"]
    assert ".tmp" not in v["error"]
    assert v["unchanged"] and v["consistent"] and v["leftovers"] == []
    return v


def _env():
    return {**os.environ, "PYTHONPATH": os.pathsep.join(
        [str(ROOT), str(HERE), os.environ.get("PYTHONPATH", "")])}


def test_file_size_limit_leaves_the_dataset_set_all_or_nothing(tmp_path):
    """Portable stand-in of a full disk: RLIMIT_FSIZE makes writes fail with EFBIG."""
    pytest.importorskip("resource")
    proc = subprocess.run([sys.executable, "-c", SCRIPT, str(tmp_path), str(HERE), "rlimit"],
                          capture_output=True, text=True, env=_env(), timeout=300)
    _verdict(proc)


def _tmpfs_command(mount_dir: Path, script_args: list[str]) -> list[str] | None:
    """A command that runs the script with ``mount_dir`` on a 128 KiB tmpfs, if possible."""
    inner = (f"mount -t tmpfs -o size=128k tmpfs {mount_dir} && "
             f"exec {sys.executable} -c \"$0\" {' '.join(script_args)}")
    for prefix in (["unshare", "-m"], ["unshare", "-rm"]):
        if shutil.which(prefix[0]) is None:
            continue
        probe = subprocess.run([*prefix, "sh", "-c", f"mount -t tmpfs -o size=8k tmpfs "
                                f"{mount_dir}"], capture_output=True, timeout=60)
        if probe.returncode == 0:
            return [*prefix, "sh", "-c", inner]
    return None


def test_disk_full_on_a_small_tmpfs_leaves_the_dataset_set_all_or_nothing(tmp_path):
    mount_dir = tmp_path / "small"
    mount_dir.mkdir()
    cmd = _tmpfs_command(mount_dir, [str(mount_dir), str(HERE), "tmpfs"])
    if cmd is None:
        pytest.skip("this platform cannot mount a tmpfs (needs mount namespaces); the "
                    "RLIMIT_FSIZE test covers the same path")
    proc = subprocess.run([*cmd[:-1], cmd[-1], SCRIPT], capture_output=True, text=True,
                          env=_env(), timeout=300)
    _verdict(proc)


def test_write_dataset_error_names_the_dataset_not_a_temporary(tmp_path, monkeypatch):
    def full(path, data):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(atomic, "_write_tmp", full)
    with pytest.raises(InputError, match=r"cannot write '.*d\.csv': the disk is full"):
        write_dataset(tmp_path / "d.csv", _rows(1), {})
    assert list(tmp_path.iterdir()) == []


# ------------------------------------------------------------- CSV designs --

@pytest.mark.parametrize("text, message", [
    ("ho_m,vc_m_s,vc_m_s,cav_ns_mm\n0.02,3,6,0.4\n", "'vc_m_s' appears twice"),
    ("ho_m,vc_m_s,cav_ns_mm\n0.02,3,0.4,9\n", "line 2 has 4 cells but the header has 3"),
    ("ho_m,vc_m_s,cav_ns_mm\n0.02,3,0.4\n0.02,3\n", "line 3 has 2 cells but the header has 3"),
], ids=["duplicate-column", "extra-cell", "missing-cell"])
def test_csv_design_with_a_malformed_row_is_refused(tmp_path, text, message):
    from surrogate.doe import load_design

    path = tmp_path / "p.csv"
    path.write_text(text)
    with pytest.raises(InputError, match=message):
        load_design(path)


def test_huge_factorial_is_refused_before_it_is_built(tmp_path):
    from surrogate.doe import full_factorial

    levels = {"ho_m": [0.01 + 1e-5 * i for i in range(100)],
              "vc_m_s": [3 + 0.001 * i for i in range(1000)],
              "cav_ns_mm": [0.4 + 0.0001 * i for i in range(100)]}
    with pytest.raises(InputError, match="10000000 trials, more than the 1000000"):
        full_factorial(levels)


def test_design_files_follow_points_and_simulator_config(tmp_path):
    from surrogate.doe import design_files

    d = tmp_path / "d.toml"
    d.write_text('[design]\nmethod = "points"\npoints = "p.csv"\nsimulator_config = "s.toml"\n')
    assert design_files(d) == [d, tmp_path / "p.csv", tmp_path / "s.toml"]
    assert design_files(tmp_path / "p.csv") == [tmp_path / "p.csv"]
