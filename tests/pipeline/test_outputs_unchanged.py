"""A small study's outputs against the files committed beside this test.

``golden/study.toml`` (the quick design, every export format, four verification
points with the exported C in the loop) is run from scratch; its table, fits,
exports, closed-loop summary and the report's text (images left out) must equal
the committed files byte for byte. A change that moves code must leave them as
they are; a change that alters an output on purpose updates the committed file
in the same commit, so the difference is in the history for review.
"""

import os
import re
import shutil
import stat
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
GOLDEN = Path(__file__).with_name("golden")
COMPARED = sorted(p.relative_to(GOLDEN).as_posix() for p in GOLDEN.rglob("*")
                  if p.is_file() and p.name not in ("study.toml", "report.txt"))
_IMAGE = re.compile(r"data:image/[a-z+]+;base64,[A-Za-z0-9+/=]+")
# plotly.js, inlined in the report: a library, not an output (its version is pinned by the env)
_PLOTLY_JS = re.compile(r"<script>/\*\*\s*\* plotly\.js.*?</script>", re.S)


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    root = tmp_path_factory.mktemp("golden")
    shutil.copytree(REPO / "studies", root / "studies")
    shutil.copy(GOLDEN / "study.toml", root / "studies" / "golden.toml")
    proc = subprocess.run([sys.executable, "-m", "surrogate", "run", "studies/golden.toml",
                           "--quiet"], cwd=root, capture_output=True, text=True,
                          preexec_fn=lambda: os.umask(0o022))
    assert proc.returncode == 0, proc.stderr[-3000:]
    return root / "runs" / "golden"


def test_the_comparison_covers_every_export_format():
    names = {Path(n).name for n in COMPARED}
    for f in ("table.csv", "fits.json", "verify.summary.json", "verify.csv",
              "crossing_table.c", "crossing_table.h", "crossing_table_int.c",
              "crossing_table.json", "crossing_table.dcm", "crossing_table.a2l",
              "crossing_table.mat", "crossing_lookup.m", "crossing_policy.csv"):
        assert f in names, f


@pytest.mark.parametrize("name", COMPARED)
def test_output_is_unchanged(run_dir, name):
    got = (run_dir / name).read_bytes()
    assert got == (GOLDEN / name).read_bytes(), f"{name} differs from tests/pipeline/golden"


def test_report_text_is_unchanged(run_dir):
    text = _PLOTLY_JS.sub("<script>plotly.js</script>",
                          _IMAGE.sub("data:image", (run_dir / "report.html").read_text()))
    assert text == (GOLDEN / "report.txt").read_text()


def test_every_file_of_the_run_has_the_permissions_the_umask_gives(run_dir):
    """Under umask 022 every file the run writes (exports, report, manifest, stores) is 0644."""
    files = [p for p in run_dir.rglob("*") if p.is_file()]
    assert len(files) > 30
    modes = {p.relative_to(run_dir).as_posix(): oct(stat.S_IMODE(p.stat().st_mode))
             for p in files}
    assert {k: m for k, m in modes.items() if m != "0o644"} == {}
