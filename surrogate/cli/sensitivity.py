"""``surrogate sensitivity``: global sensitivity and trend robustness of a study."""

from __future__ import annotations

import argparse
import shlex

from surrogate.cli._args import add_jobs, add_scheduler

NAME = "sensitivity"
HELP = ("Global sensitivity (Morris, Sobol') of the metrics and of the paper's statements to "
        "the unpublished vehicle parameters, each sampled vehicle run as a resumable DoE "
        "campaign; writes indices, trend robustness, figures and report.html.")
ORDER = 70
OWN_QUIET = True  # --quiet: no progress bar, no summary


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("study", metavar="STUDY", help="sensitivity study TOML "
                        "(e.g. studies/sensitivity.toml)")
    add_jobs(parser)
    add_scheduler(parser)
    parser.add_argument("--run-dir", metavar="DIR", default=None,
                        help="output folder (default: the study's run_dir)")
    parser.add_argument("--dry-run", action="store_true",
                        help="check the study and print its cost, run nothing")


def run(args: argparse.Namespace) -> int:
    import dataclasses

    from surrogate.doe import check_jobs
    from surrogate.sensitivity import load_sensitivity_study, run_sensitivity
    from surrogate.sensitivity.study import sobol_cost_line

    study = load_sensitivity_study(args.study)
    if args.run_dir:
        study = dataclasses.replace(
            study, study=dataclasses.replace(study.study, run_dir=args.run_dir))
    check_jobs(args.jobs, args.scheduler)
    if args.dry_run:
        n = len(study.design(study.base_config(), "reduced"))
        print(f"{study.study.name}: {len(study.names)} parameters; 1 + {study.n_morris()} "
              f"Morris + {study.n_sobol()} Sobol' vehicles x {n} trials = "
              f"{study.n_trials() + n} trials into {study.run_dir}")
        if not study.sobol.run:
            print(sobol_cost_line(study))
        return 0
    words = ["surrogate", "sensitivity", args.study]
    if args.run_dir:
        words += ["--run-dir", args.run_dir]
    if args.scheduler:
        words += ["--scheduler", args.scheduler]
    result = run_sensitivity(study, jobs=args.jobs, scheduler=args.scheduler,
                             progress=False if args.quiet else None,
                             command=shlex.join(words))
    if not args.quiet:
        print(result.summary_line())
        print(result.sobol_line())
        for _, r in result.robustness.iterrows():
            extra = f" ({r['flipped_by']})" if r["flipped_by"] else ""
            print(f"  {r['id']} {r['verdict']}{extra}: {r['statement']} - holds on "
                  f"{r['holds_share']:.0%} of the vehicles")
    return 0
