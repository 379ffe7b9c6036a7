"""``surrogate verify``: closed-loop check of a table in the simulator."""

from __future__ import annotations

import sys

NAME = "verify"
HELP = ("Simulate seeded (vc, hO) points off the DoE grid in closed loop with the table (c_AV "
        "at its maximum until detection, then the table's c_AV and torque policy) and with "
        "the baseline (maximum damping, hold-speed torque); report improvement, rates and "
        "prediction error with 95-percent intervals.")
ORDER = 60
OWN_QUIET = True  # --quiet: no progress bar, no report text (the --fail-under line stays)


def _fraction(text):
    import argparse

    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number in [0, 1], got {text!r}") from None
    if not 0.0 <= x <= 1.0:
        raise argparse.ArgumentTypeError(f"must be a number in [0, 1], got {text!r}")
    return x


def add_arguments(parser) -> None:
    import argparse

    from surrogate.cli._args import add_jobs, add_scheduler

    parser.add_argument("table", metavar="TABLE.csv", help="table written by 'surrogate optimise'")
    from surrogate.verify import VerifyOptions

    d = VerifyOptions()
    parser.add_argument("--points", type=int, default=d.points,
                        help=f"number of points (default {d.points})")
    parser.add_argument("--seed", type=int, default=d.seed,
                        help=f"seed of the points and the noise (default {d.seed})")
    parser.add_argument("--fits", metavar="FITS.json",
                        help="compare the simulation with these surrogates' predictions "
                        "(default: the table's predicted columns, interpolated)")
    parser.add_argument("--sim-config", metavar="TOML", help="simulator config (TOML)")
    parser.add_argument("--out", metavar="REPORT.csv",
                        help="write the per-point results (and REPORT.summary.json; the "
                        "runner's trials and store in REPORT_trials/)")
    parser.add_argument("--mdf-points", type=int, default=d.mdf_points, metavar="N",
                        help="with --out, write the closed-loop time series of the first N "
                        "points, with the table and with the baseline, as MDF4 files in mdf/ "
                        "beside REPORT.csv; needs asammdf (pip install 'surrogate[mdf]') "
                        f"(default {d.mdf_points}: none)")
    parser.add_argument("--sil", action=argparse.BooleanOptionalAction, default=d.sil,
                        help="software in the loop: build the exported crossing_table.c with "
                        "the system C compiler ($CC, cc or gcc) and call it through ctypes at "
                        "every decision; built in a private cache ($SURROGATE_SIL_CACHE, else "
                        "$XDG_CACHE_HOME/surrogate/sil or ~/.cache/surrogate/sil) "
                        f"(default {'on' if d.sil else 'off'})")
    parser.add_argument("--detection-distance-m", type=float, default=d.detection_distance_m,
                        metavar="M", help="obstacle detected this far ahead "
                        f"(default {d.detection_distance_m:g} m)")
    parser.add_argument("--damper-time-constant-s", type=float,
                        default=d.damper_time_constant_s, metavar="S",
                        help="first-order lag of the damper "
                        f"(default {d.damper_time_constant_s:g} s)")
    parser.add_argument("--sigma-ho-m", type=float, default=d.sigma_ho_m, metavar="M",
                        help=f"Gaussian noise of the measured hO (default {d.sigma_ho_m:g} m)")
    parser.add_argument("--sigma-vc-m-s", type=float, default=d.sigma_vc_m_s, metavar="M_S",
                        help=f"Gaussian noise of the measured vc (default {d.sigma_vc_m_s:g} m/s)")
    parser.add_argument("--sweep-points", type=int, default=d.sweep_points, metavar="N",
                        help="repeat the first N points at other noise levels and lags "
                        f"(default {d.sweep_points}: no sweep)")
    parser.add_argument("--law-arm", action=argparse.BooleanOptionalAction, default=d.law_arm,
                        help="with a table that carries a flight law, also run the baseline's "
                        "decisions with the law: what the law alone does (default on)")
    parser.add_argument("--landing-sweep-points", type=int, default=d.landing_sweep_points,
                        metavar="N", help="repeat the first N points with the drive's no-load "
                        "speed and rotor inertia and the IMU's noise and latency changed "
                        f"(default {d.landing_sweep_points}: no sweep)")
    add_jobs(parser, type=int)
    add_scheduler(parser)
    parser.add_argument("--store", metavar="STORE.sqlite",
                        help="trial store (default: REPORT_trials/trials.sqlite with --out, "
                        "else none kept)")
    parser.add_argument("--retry-failed", action=argparse.BooleanOptionalAction, default=False,
                        help="run again the stored trials that failed (default off; those that "
                        "failed because the C lookup could not be built run again in any case)")
    parser.add_argument("--fail-under", type=_fraction, metavar="FRACTION",
                        help="exit 1 if the table is no worse than the baseline at fewer than "
                        "this fraction of the points")


def run(args) -> int:
    from surrogate.stages import VerifyOptions, verify_closed_loop, verify_paths

    opts = VerifyOptions(points=args.points, seed=args.seed, sil=args.sil,
                         detection_distance_m=args.detection_distance_m,
                         damper_time_constant_s=args.damper_time_constant_s,
                         sigma_ho_m=args.sigma_ho_m, sigma_vc_m_s=args.sigma_vc_m_s,
                         sweep_points=args.sweep_points, law_arm=args.law_arm,
                         landing_sweep_points=args.landing_sweep_points,
                         mdf_points=args.mdf_points)
    report = verify_closed_loop(args.table, opts, fits=args.fits, sim_config=args.sim_config,
                                out=args.out, jobs=args.jobs, scheduler=args.scheduler,
                                store=args.store, progress=False if args.quiet else None,
                                retry_failed=args.retry_failed)
    for note in report.notes:
        print(note, file=sys.stderr)
    if not args.quiet:
        print(report.text())
    if args.out and not args.quiet:
        out, side = verify_paths(args.out)
        print(f"wrote {out} and {side.name}")
        if args.mdf_points > 0:
            from surrogate.verify.mdf import mdf_dir

            print(f"wrote the MDF4 files of {min(args.mdf_points, len(report.points))} points "
                  f"(table and baseline) in {mdf_dir(args.out)}")
    if args.fail_under is not None:
        line = report.gate_line(args.fail_under)
        if report.no_worse_fraction < args.fail_under:
            print(line, file=sys.stderr)
            return 1
        print(line)  # what --fail-under asked, quiet or not
    return 0
