"""``surrogate verify``: closed-loop check of a table in the simulator."""

from __future__ import annotations

NAME = "verify"
HELP = ("Simulate seeded (vc, hO) points off the DoE grid with the table's settings and with "
        "the baseline (maximum damping, hold-speed torque); report improvement and "
        "prediction error.")
ORDER = 60


def add_arguments(parser) -> None:
    parser.add_argument("table", metavar="TABLE.csv", help="table written by 'surrogate optimise'")
    parser.add_argument("--points", type=int, default=20, help="number of points (default 20)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the points (default 0)")
    parser.add_argument("--fits", metavar="FITS.json",
                        help="compare the simulation with these surrogates' predictions "
                        "(default: the table's predicted columns, interpolated)")
    parser.add_argument("--sim-config", metavar="TOML", help="simulator config (TOML)")
    parser.add_argument("--out", metavar="REPORT.csv",
                        help="write the per-point results (and REPORT.summary.json)")


def run(args) -> int:
    from surrogate.stages import VerifyOptions, verify_closed_loop, verify_paths

    report = verify_closed_loop(args.table, VerifyOptions(points=args.points, seed=args.seed),
                                fits=args.fits, sim_config=args.sim_config, out=args.out)
    print(report.text())
    if args.out:
        out, side = verify_paths(args.out)
        print(f"wrote {out} and {side.name}")
    return 0
