"""``surrogate refine``: a study's chain through its refinement rounds."""

from __future__ import annotations

import sys

NAME = "refine"
HELP = ("Run a study with a [refine] table: its chain, then rounds of trials where the "
        "closed loop is wrong (refit, re-optimise, re-verify each round).")
ORDER = 6
OWN_QUIET = True


def add_arguments(parser) -> None:
    """Declare the options of ``surrogate refine``."""
    from surrogate.cli._args import add_jobs, add_scheduler

    parser.add_argument("study", metavar="STUDY.toml", help="the study file, with [refine]")
    add_jobs(parser, type=int, more="; given neither, the study's [doe] jobs")
    add_scheduler(parser, more="; given neither, the study's [doe] scheduler")
    parser.add_argument("--force", action="store_true",
                        help="rerun stages even if up to date")


def run(args) -> int:
    from surrogate.errors import InputError
    from surrogate.pipeline import load_study, run_pipeline

    study = load_study(args.study)
    if study.refine is None or not study.refine.enabled:
        raise InputError(f"{args.study}: no [refine] table with budget_trials > 0; add one, "
                         "e.g. [refine] budget_trials = 300, rounds = 3")
    result = run_pipeline(study, jobs=args.jobs, scheduler=args.scheduler, force=args.force,
                          quiet=args.quiet)
    for rec in result.stages:
        extra = f" in {rec.seconds:.1f} s" if rec.action == "ran" else ""
        sys.stdout.write(f"{rec.name:9s} {rec.action}{extra}\n")
    rounds = result.run_dir / "refine" / "rounds.csv"
    sys.stdout.write(f"rounds: {rounds}\n")
    return 0
