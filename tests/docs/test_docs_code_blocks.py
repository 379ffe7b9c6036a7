"""Every code block of the docs' pages runs, or says why not.

``>>>`` blocks are doctests (``test_docs_build.py``). The other blocks (``::``
literal blocks and ``.. code-block::``) are read here:

- ``python`` blocks are executed; ``toml`` blocks parsed; a block that opens
  with ``{`` is JSON and parsed;
- shell blocks (their lines start with a command: ``surrogate``, ``python``,
  ``pip``, ``dask``, ``for``, or ``$``) run in a temporary directory that holds
  a copy of ``studies/`` and the small inputs of :data:`INPUTS`, through
  ``python -m surrogate`` of this checkout. A command whose output the block
  shows after ``$`` must print it;
- a usage line (``[--option ...]`` or an upper-case placeholder such as
  ``FITS.json``) is not run: every option it names must be one of its
  subcommand's;
- a command that runs a long campaign runs with ``--dry-run`` (its checks
  and its plan: :data:`DRY_RUN`); a command in :data:`NOT_EXECUTED` is not
  run, for the reason given there. That list is kept small (a test says so);
- any other block is an output or a declaration (C), shown for reading.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import textwrap
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs"

#: Commands not run (matched by their start), and why.
NOT_EXECUTED = {
    "pip install": "installs the package: the test runs in that installation",
    "python3 -m venv": "creates and installs a virtual environment: the test runs in one",
    "dask ": "starts a Dask scheduler or worker on other machines",
    "surrogate run studies/paper.toml": "the main job, about 5 min on 2 cores; "
    "tests/pipeline run the same command on studies/quick.toml",
    "surrogate calibrate": "a least-squares fit or a screening of vehicles, minutes of "
    "simulations; tests/sensitivity/test_sensitivity_cli.py runs it on a tiny reference",
    "python benchmarks/": "a benchmark prints figures in minutes; benchmarks are not tests",
}
#: Commands run with ``--dry-run`` appended (matched by their start): their campaign would
#: take minutes; the dry run checks the design, the options and the outputs.
DRY_RUN = ("surrogate doe paper", "surrogate doe studies/", "surrogate sensitivity")
#: The small inputs the commands of the pages name.
INPUTS = {
    # doe.rst: a design with a speed outside the simulator's range
    "bad.toml": '[design]\nname = "bad"\nmethod = "factorial"\n\n[factors]\n'
                "ho_wr = [0.25]\nvc_m_s = [10.0, 45]\ncav_ns_mm = [1.0]\n",
    # sensitivity.rst: the simulator config written by surrogate calibrate --config-out
    "my_vehicle.toml": "[vehicle]\nhub_mass_kg = 0.12\n",
}
_COMMAND = re.compile(r"^(\$ )?(surrogate|python3?|pip|dask|for|done)\b")
_PLACEHOLDER = re.compile(r"\[|\b[A-Z][A-Z_]+(\.[a-z]+)?\b|\|")


def blocks(text: str):
    """``(line, language, body)`` of every literal block and code-block of a page."""
    lines = text.splitlines()
    i = 0
    while i < len(lines):
        line = lines[i]
        m = re.match(r"^(\s*)\.\. code-block::\s*(\S*)", line)
        literal = line.rstrip().endswith("::") and not re.match(r"^\s*\.\. ", line)
        if not (m or literal):
            i += 1
            continue
        base = len(line) - len(line.lstrip())
        j = i + 1
        while m and j < len(lines) and lines[j].strip().startswith(":"):
            j += 1
        body = []
        while j < len(lines) and (not lines[j].strip()
                                  or len(lines[j]) - len(lines[j].lstrip()) > base):
            body.append(lines[j])
            j += 1
        yield i + 1, (m.group(2) if m else ""), textwrap.dedent("\n".join(body)).strip("\n")
        i = j


def _all_blocks():
    out = []
    for page in sorted(DOCS.glob("*.rst")):
        for line, lang, body in blocks(page.read_text()):
            out.append(pytest.param(page.name, lang, body, id=f"{page.stem}:{line}"))
    return out


def _kind(lang: str, body: str) -> str:
    if ">>>" in body:
        return "doctest"
    if lang in ("python", "toml", "json"):
        return lang
    if lang in ("sh", "shell", "bash", "console") or _COMMAND.match(body.lstrip()):
        return "shell"
    return "json" if body.lstrip().startswith("{") else "sample"


def _commands(body: str) -> list[tuple[str, list[str]]]:
    """The commands of a shell block (continuations joined, a loop kept whole), each with
    the output lines the block shows after it."""
    out: list[tuple[str, list[str]]] = []
    dollar = any(ln.startswith("$ ") for ln in body.splitlines())
    current, loop = None, False
    for raw in body.splitlines():
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        if current is not None:  # after a backslash, or in a loop
            current += ("; " if loop else " ") + line
        elif out and not dollar and line.startswith(("[", "--")):  # a usage's next line
            out[-1] = (out[-1][0] + " " + line, out[-1][1])
            continue
        elif (dollar and not raw.startswith("$ ")) or (not dollar and not _COMMAND.match(line)):
            if out:
                out[-1][1].append(line)  # what the command prints
            continue
        else:
            current = line[2:] if line.startswith("$ ") else line
            loop = current.startswith("for ")
        if current.endswith("\\"):
            current = current[:-1].rstrip()
            continue
        if loop and not current.endswith("done"):
            continue
        out.append((current.replace("do;", "do"), []))
        current, loop = None, False
    return out


def _not_executed(command: str) -> str | None:
    return next((why for start, why in NOT_EXECUTED.items() if command.startswith(start)), None)


def _is_usage(command: str) -> bool:
    return command.startswith("surrogate ") and bool(_PLACEHOLDER.search(command))


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    """A directory with a copy of studies/, the pages' small inputs and a ``surrogate``
    command of this checkout on the PATH."""
    root = tmp_path_factory.mktemp("docs-commands")
    shutil.copytree(ROOT / "studies", root / "studies")
    for name, text in INPUTS.items():
        (root / name).write_text(text)
    bin_dir = root / "bin"
    bin_dir.mkdir()
    script = bin_dir / "surrogate"
    script.write_text(f'#!/bin/sh\nexec "{sys.executable}" -m surrogate "$@"\n')
    script.chmod(0o755)
    env = {**os.environ, "PATH": f"{bin_dir}{os.pathsep}{os.environ['PATH']}",
           "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]),
           "MPLBACKEND": "Agg"}
    return root, env


def _check_usage(command: str) -> None:
    from surrogate.cli import build_parser

    words = command.split()
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command").choices
    assert words[1] in sub, f"no subcommand {words[1]!r}: {command}"
    known = {o for a in sub[words[1]]._actions for o in a.option_strings}
    named = set(re.findall(r"(?<![\w-])(--[a-z][a-z0-9-]*)", command))
    assert named <= known, f"{command}: {sorted(named - known)} not options of {words[1]}"


@pytest.mark.parametrize("page, lang, body", _all_blocks())
def test_docs_code_block_runs(page, lang, body, workdir):
    kind = _kind(lang, body)
    if kind == "python":
        exec(compile(body, f"{page} block", "exec"), {"__name__": "__docs__"})
    elif kind == "toml":
        assert tomllib.loads(body)
    elif kind == "json":
        assert json.loads(body)
    elif kind == "shell":
        root, env = workdir
        for command, shown in _commands(body):
            if _is_usage(command):
                _check_usage(command)
                continue
            if _not_executed(command) is not None:
                continue
            if command == "echo $?":  # the exit code: checked with the command before
                continue
            if command.startswith(DRY_RUN):
                command += " --dry-run"
            proc = subprocess.run(["bash", "-c", command], cwd=root, env=env,
                                  capture_output=True, text=True, timeout=600)
            expected_error = [ln for ln in shown if ln.startswith("surrogate: error:")]
            if expected_error:
                assert proc.returncode == 2, (command, proc.stderr)
                assert proc.stderr.strip().splitlines() == expected_error, proc.stderr
            else:
                assert proc.returncode == 0, (command, proc.stderr[-2000:])


def test_the_commands_not_executed_are_few_and_all_on_the_pages():
    assert len(NOT_EXECUTED) <= 6 and len(DRY_RUN) <= 3
    commands = [c for page in DOCS.glob("*.rst") for _, lang, body in blocks(page.read_text())
                if _kind(lang, body) == "shell" for c, _ in _commands(body)]
    for start in (*NOT_EXECUTED, *DRY_RUN):
        assert any(c.startswith(start) for c in commands), f"{start!r} is on no page"
    run = [c for c in commands if _not_executed(c) is None]
    assert len(run) >= 2 * len([c for c in commands if _not_executed(c) is not None]) // 3


def test_every_page_block_is_recognised():
    kinds = {}
    for page in DOCS.glob("*.rst"):
        for _, lang, body in blocks(page.read_text()):
            kinds[_kind(lang, body)] = kinds.get(_kind(lang, body), 0) + 1
    assert kinds.get("shell", 0) >= 15 and kinds.get("toml", 0) >= 1, kinds


def test_the_main_jobs_times_quoted_are_the_measured_ones():
    figures = json.loads((ROOT / "benchmarks" / "main_job_times.json").read_text())
    wall = f"{figures['wall_s']} s"
    for page in (ROOT / "README.md", DOCS / "quickstart.rst", DOCS / "reproducing.rst"):
        text = " ".join(page.read_text().split())
        about = f"about {round(figures['wall_s'] / 60)} min"
        assert wall in text and about in text, page
        assert figures["command"] in text or page.name == "quickstart.rst", page
    text = " ".join((DOCS / "reproducing.rst").read_text().split())
    for stage, seconds in figures["stages_s"].items():
        assert f"{seconds:g} s" in text, stage
    assert abs(sum(figures["stages_s"].values()) - figures["wall_s"]) < 5
