"""``surrogate doe``: run a DoE campaign into a dataset CSV."""

from __future__ import annotations

import argparse

from surrogate.cli._args import add_jobs, add_scheduler, declared_default, declared_help

NAME = "doe"
HELP = ("Run a design of experiments (the paper's Table 1 or a design file) on local "
        "processes or a Dask cluster; resumable, writes a dataset CSV with provenance.")
ORDER = 20
OWN_QUIET = True  # --quiet: no progress bar, no summary line


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare the options of ``surrogate doe`` (defaults: :class:`DoeOptions`)."""
    from surrogate.doe import NAMED_DESIGNS
    from surrogate.stages.doe import DoeOptions

    names = ", ".join(sorted(NAMED_DESIGNS))
    parser.add_argument(
        "design", metavar="DESIGN",
        help=f"a named design ({names}: Table 1, 125 trials), a design .toml file "
        "or a .csv file of points",
    )
    parser.add_argument(
        "--out", required=True, metavar="FILE",
        help="dataset CSV to write; its provenance goes to FILE with suffix .json",
    )
    add_jobs(parser, default=declared_default(DoeOptions, "jobs"))
    add_scheduler(parser, default=declared_default(DoeOptions, "scheduler"))
    parser.add_argument(
        "--store", metavar="FILE", default=None,
        help="SQLite trial store, where finished trials are kept between runs "
        "(default: FILE with suffix .sqlite)",
    )
    parser.add_argument(
        "--config", metavar="TOML", default=None,
        help="simulator config file (default: the design's own, else the built-in defaults)",
    )
    parser.add_argument(
        "--retry-failed", action=argparse.BooleanOptionalAction,
        default=declared_default(DoeOptions, "retry_failed"),
        help=declared_help(DoeOptions, "retry_failed"),
    )
    parser.add_argument(
        "--trial-function", metavar="MODULE:NAME",
        default=declared_default(DoeOptions, "trial_function"),
        help=declared_help(DoeOptions, "trial_function"),
    )
    parser.add_argument(
        "--dry-run", action="store_true",
        help="check the design and the output, print the plan, run nothing",
    )


def run(args: argparse.Namespace) -> int:
    from surrogate.stages import DoeOptions, doe_command, plan_doe, run_doe

    options = DoeOptions(jobs=args.jobs, scheduler=args.scheduler,
                         trial_function=args.trial_function, retry_failed=args.retry_failed,
                         **({"progress": False} if args.quiet else {}))
    if args.dry_run:  # the checks of the real run, nothing written
        print(plan_doe(args.design, args.out, options, config=args.config, store=args.store))
        return 0
    result = run_doe(args.design, args.out, options, config=args.config, store=args.store,
                     command=doe_command(args.design, args.out, options, config=args.config,
                                         store=args.store))
    if not args.quiet:
        print(result.summary())
    return 0
