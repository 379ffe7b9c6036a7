"""``surrogate run``: the whole chain from a study file, redoing only what changed."""

from __future__ import annotations

import sys

NAME = "run"
HELP = ("Run a study (doe -> fit -> optimise -> export -> verify -> report) into its run "
        "directory; stages whose inputs did not change are skipped.")
ORDER = 5
OWN_QUIET = True  # --quiet: no progress bars, no summary (the stage lines stay)


def add_arguments(parser) -> None:
    """Declare the options of ``surrogate run`` (where trials run: :class:`DoeOptions`)."""
    from surrogate.cli._args import add_jobs, add_scheduler
    from surrogate.pipeline.runner import STAGE_NAMES

    study = "; given neither, the study's [doe] {} (either replaces both)"
    parser.add_argument("study", metavar="STUDY.toml", help="the study file")
    # the library checks the number (one message for the option and the study's key)
    add_jobs(parser, type=int, more=study.format("jobs"))
    add_scheduler(parser, more=study.format("scheduler"))
    parser.add_argument("--force", action="store_true",
                        help="rerun stages even if up to date, and write into a run directory "
                        "that holds files surrogate run did not write")
    parser.add_argument("--only", choices=STAGE_NAMES, default=None,
                        help="run one stage alone (its inputs must exist)")


def run(args) -> int:
    from surrogate.pipeline import load_study, run_pipeline

    study = load_study(args.study)
    result = run_pipeline(study, jobs=args.jobs, scheduler=args.scheduler, force=args.force,
                          only=args.only, quiet=args.quiet)
    for rec in result.stages:
        extra = f" in {rec.seconds:.1f} s" if rec.action == "ran" else ""
        sys.stdout.write(f"{rec.name:9s} {rec.action}{extra}\n")
    if not result.ran:
        sys.stdout.write("nothing to do: every stage is up to date\n")
    sys.stdout.write(f"run directory: {result.run_dir}\n")
    if not args.quiet:
        for line in result.summary():
            sys.stdout.write(line + "\n")
    return 0
