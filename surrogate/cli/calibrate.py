"""``surrogate calibrate``: fit the unpublished parameters to reference trials or the paper."""

from __future__ import annotations

import argparse
import json
import os
import shlex
from pathlib import Path

from surrogate.cli._args import add_jobs, add_scheduler, positive_int

NAME = "calibrate"
HELP = ("Fit the unpublished vehicle parameters, within their plausible ranges, to a CSV of "
        "measured or externally simulated trials (least squares, with standard errors), or "
        "search the plausible vehicles for the one on which most of the paper's statements "
        "hold (--statements STUDY).")
ORDER = 75


def _names(text: str) -> list[str]:
    return [t.strip() for t in text.split(",") if t.strip()]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from surrogate.sensitivity.calibrate import CALIBRATION_METRICS

    parser.add_argument("reference", metavar="REFERENCE", nargs="?", default=None,
                        help="CSV of trials: ho_m, vc_m_s, cav_ns_mm (tau_nm optional) and "
                        f"metric columns ({', '.join(CALIBRATION_METRICS)})")
    parser.add_argument("--params", type=_names,
                        default=["mass_kg", "cylinder_stroke_m", "motor_torque_limit_nm"],
                        metavar="A,B,...", help="parameters to fit (default: mass_kg,"
                        "cylinder_stroke_m,motor_torque_limit_nm)")
    parser.add_argument("--metrics", type=_names, default=None, metavar="A,B,...",
                        help="metrics to fit (default: every metric column of REFERENCE)")
    parser.add_argument("--config", metavar="TOML", default=None,
                        help="simulator config of everything not fitted (default: built-in)")
    parser.add_argument("--out", metavar="FILE", default=None,
                        help="write the fit (values, standard errors, correlation) as JSON")
    parser.add_argument("--config-out", metavar="TOML", default=None,
                        help="write the fitted simulator config, for surrogate doe --config")
    parser.add_argument("--max-evaluations", type=positive_int, default=60, metavar="N",
                        help="limit on the evaluations, each simulating every reference "
                        "trial (default: 60)")
    parser.add_argument("--statements", metavar="STUDY", default=None,
                        help="instead of REFERENCE: search the plausible vehicles of this "
                        "sensitivity study for the one on which most paper statements hold")
    parser.add_argument("--confirm", type=positive_int, default=2, metavar="K",
                        help="with --statements: candidates confirmed on the paper's full "
                        "design (default: 2)")
    parser.add_argument("--run-dir", metavar="DIR", default=None,
                        help="with --statements: the study's output folder (default: its "
                        "run_dir; the sensitivity run's trials there are reused)")
    add_jobs(parser)
    add_scheduler(parser, more=" (with --statements)")


def _check_out(path: str | None, suffix: str, flag: str) -> None:
    from surrogate.errors import InputError

    if path is None:
        return
    p = Path(path)
    if p.suffix.lower() != suffix:
        raise InputError(f"{flag} must name a {suffix} file, got {path!r}")
    if p.is_dir() or not os.access(p.parent if str(p.parent) else ".", os.W_OK):
        raise InputError(f"{flag} {path!r} is not writable; choose a writable location")


def _statements(args) -> int:
    import dataclasses

    from surrogate.doe import check_jobs
    from surrogate.sensitivity import load_sensitivity_study
    from surrogate.sensitivity.calibrate import calibrate_statements

    study = load_sensitivity_study(args.statements)
    if args.run_dir:
        study = dataclasses.replace(
            study, study=dataclasses.replace(study.study, run_dir=args.run_dir))
    check_jobs(args.jobs, args.scheduler)
    words = ["surrogate", "calibrate", "--statements", args.statements]
    res = calibrate_statements(study, confirm=args.confirm, jobs=args.jobs,
                               scheduler=args.scheduler,
                               command=shlex.join(words))
    held = {r["vehicle"]: int(r["holding"]) for _, r in res.confirmed.iterrows()}
    print("statements holding on the paper's design: "
          + ", ".join(f"{k} {v}/{len(res.table)}" for k, v in held.items()))
    prop = res.proposal()
    if prop is None:
        print("no plausible vehicle screened makes more statements hold than the defaults")
    else:
        print(f"proposal ({res.best}): "
              + ", ".join(f"{k}={v:.4g}" for k, v in prop.items()))
    print(f"before/after table: {res.run_dir / 'statements' / 'before_after.csv'}")
    return 0


def run(args: argparse.Namespace) -> int:
    from surrogate.errors import InputError

    if (args.reference is None) == (args.statements is None):
        raise InputError("calibrate needs either REFERENCE (a CSV of trials) or "
                         "--statements STUDY, not both or neither")
    if args.statements is not None:
        given = [f for f, v in (("--out", args.out), ("--config-out", args.config_out)) if v]
        if given:
            raise InputError(f"{given[0]} is for a fit to REFERENCE; with --statements the "
                             "results go to the study's run directory (statements/"
                             f"before_after.csv, or --run-dir); leave {given[0]} out")
        return _statements(args)
    if args.scheduler is not None:
        raise InputError("--scheduler is for --statements; a fit to REFERENCE runs on "
                         "--jobs local processes")
    _check_out(args.out, ".json", "--out")
    _check_out(args.config_out, ".toml", "--config-out")
    from surrogate._paths import refuse_overwrite

    refuse_overwrite({"--out": args.out, "--config-out": args.config_out},
                     {"REFERENCE": args.reference, "--config": args.config})
    from surrogate.sensitivity.calibrate import calibrate, read_reference
    from surrogate.sim.config import load_sim_config

    ref = read_reference(args.reference, args.metrics)
    base = load_sim_config(args.config)
    fit = calibrate(ref, args.params, metrics=args.metrics, base=base,
                    jobs=args.jobs or os.cpu_count() or 1,
                    max_evaluations=args.max_evaluations)
    print(f"{len(ref)} trials x {len(fit.metrics)} metrics, {fit.n_evaluations} evaluations; "
          f"RMS relative residual {fit.rms_start:.3g} -> {fit.rms:.3g}")
    for _, r in fit.table().iterrows():
        flag = "  (at a bound of its range)" if r["at_bound"] else ""
        print(f"  {r['parameter']} = {r['fitted']:.5g} +/- {r['std']:.2g} "
              f"(start {r['start']:.4g}, range [{r['low']:g}, {r['high']:g}]){flag}")
    from surrogate._atomic import write_text

    if args.out:
        write_text(args.out, json.dumps(fit.to_dict(), indent=2))
    if args.config_out:
        import tomli_w

        write_text(args.config_out, tomli_w.dumps(fit.config().to_dict()))
    return 0
