"""What the terminal shows: examples in every --help, one wording of the shared options,
--quiet everywhere, a progress indicator for the stages without bars, the run's summary."""

from __future__ import annotations

import json
import re

import pandas as pd
import pytest

from surrogate.cli import _subcommand_modules, build_parser, main
from surrogate.cli._args import QUIET_HELP
from surrogate.cli._examples import EXAMPLES
from surrogate.pipeline._activity import activity
from surrogate.pipeline._stages import STAGES
from surrogate.pipeline.summary import run_summary

NAMES = [m.NAME for m in _subcommand_modules()]


def _help(name: str) -> str:
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    return sub.choices[name].format_help()


def _option_help(name: str, option: str) -> str | None:
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command").choices[name]
    for action in sub._actions:
        if option in action.option_strings:
            return " ".join(action.help.split())
    return None


@pytest.mark.parametrize("name", NAMES)
def test_every_help_ends_with_an_example_of_its_own_subcommand(name):
    text = _help(name)
    tail = text.rsplit("example:\n", 1)
    assert len(tail) == 2, text[-400:]
    assert tail[1].strip().startswith(f"surrogate {name} "), tail[1]


def test_every_example_names_only_options_its_subcommand_has():
    for name, (command, _) in EXAMPLES.items():
        text = _help(name)
        for option in re.findall(r"(--[a-z][a-z-]*)", command):
            assert option in text, (name, option)


@pytest.mark.parametrize("name", NAMES)
def test_every_subcommand_has_quiet_worded_alike(name):
    assert _option_help(name, "--quiet") == QUIET_HELP
    assert _option_help(name, "-q") == QUIET_HELP


@pytest.mark.parametrize("option", ["--jobs", "--scheduler"])
def test_jobs_and_scheduler_are_worded_alike(option):
    helps = {n: _option_help(n, option) for n in NAMES}
    helps = {n: h for n, h in helps.items() if h is not None}
    assert {"run", "doe", "verify", "sensitivity", "calibrate"} <= set(helps)
    # the same declaration opens every one of them (what follows says what a missing
    # option means for that subcommand)
    first = {h.split(";")[0] for h in helps.values()}
    assert len(first) == 1, helps


def test_quiet_drops_the_standard_output_of_a_subcommand_that_prints(tmp_path, capsys):
    # an error still reaches stderr, as one line and exit code 2
    assert main(["validate", str(tmp_path / "no.json"), str(tmp_path / "no.csv"), "-q"]) == 2
    cap = capsys.readouterr()
    assert cap.out == "" and "surrogate: error:" in cap.err


def test_quiet_simulate_prints_nothing_but_still_runs(capsys):
    assert main(["simulate", "--ho", "0.25wr", "--vc", "6", "--cav", "1.0", "--json"]) == 0
    loud = capsys.readouterr().out
    assert json.loads(loud)
    assert main(["simulate", "--ho", "0.25wr", "--vc", "6", "--cav", "1.0", "--json",
                 "--quiet"]) == 0
    assert capsys.readouterr().out == ""


def test_stages_without_bars_of_their_own_get_the_elapsed_time_indicator():
    bars = {s.name: s.bars for s in STAGES}
    assert bars["doe"] and bars["verify"] and bars["flight"]
    assert not (bars["fit"] or bars["optimise"] or bars["report"])


def test_activity_shows_the_name_and_the_time_and_nothing_when_off(capsys):
    with activity("optimise", enabled=True):
        pass
    err = capsys.readouterr().err
    assert "optimise: 00:00" in err, repr(err)
    with activity("optimise", enabled=False):
        pass
    assert capsys.readouterr().err == ""


def _run_dir(tmp_path, landing=None):
    run = tmp_path / "run"
    (run / "verify").mkdir(parents=True)
    (run / "optimise").mkdir()
    (run / "export").mkdir()
    summary = {"n_points": 40, "no_worse": {"fraction": 0.9, "lo": 0.77, "hi": 0.96, "n": 40}}
    if landing is not None:
        summary["landing"] = landing
    (run / "verify" / "verify.summary.json").write_text(json.dumps(summary))
    pd.DataFrame({"vc_m_s": [4.0, 6.0, 8.0], "feasible": [True, False, True]}).to_csv(
        run / "optimise" / "table.csv", index=False)
    (run / "export" / "crossing_table.c").write_text("")
    (run / "report.html").write_text("<html></html>")
    manifest = {"stages": {"export": {"files": ["export/crossing_table.c"]}}}
    (run / "manifest.json").write_text(json.dumps(manifest))
    return run


def test_run_summary_gives_verdict_cells_exports_and_report(tmp_path):
    run = _run_dir(tmp_path)
    lines = run_summary(run)
    assert lines[0] == ("verdict: no worse than the baseline at 90.0 % of 40 points "
                        "(95 % interval 77.0-96.0 %)")
    assert lines[1] == "table: 3 cells, 2 feasible, 1 fallback (no admissible point)"
    assert lines[2].startswith("exports (1 files in ") and lines[2].endswith("crossing_table.c")
    assert lines[3] == f"report: {run / 'report.html'}"


def test_run_summary_gives_the_landing_verdict_and_its_failing_checks(tmp_path):
    landing = {"pass": False, "checks": [{"check": "tip-over rate", "pass": False},
                                         {"check": "crossing rate", "pass": True}]}
    line = run_summary(_run_dir(tmp_path, landing))[0]
    assert line.endswith("; landing FAIL (1 of 2 checks pass; failing: tip-over rate)"), line
