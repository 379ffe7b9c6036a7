"""``surrogate simulate``: one crossing trial."""

from __future__ import annotations

import json
import math
import sys

from surrogate.errors import InputError

NAME = "simulate"
HELP = "Simulate one obstacle crossing and print its metrics."
ORDER = 10


def parse_height(text: str, wheel_radius_m: float) -> float:
    """Parse ``--ho``: metres (``0.0186``) or a fraction of the wheel radius (``0.25wr``).

    Examples
    --------
    >>> parse_height("0.25wr", 0.0745)
    0.018625
    >>> parse_height("0.05", 0.0745)
    0.05
    """
    s = text.strip().lower()
    try:
        if s.endswith("wr"):
            return float(s[:-2]) * wheel_radius_m
        return float(s)
    except ValueError:
        raise InputError(f"--ho must be a height in metres or a fraction of the wheel "
                         f"radius with the suffix wr (e.g. 0.25wr), got {text!r}") from None


def add_arguments(parser) -> None:
    import argparse

    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.add_argument("--ho", required=True, metavar="H",
                        help="obstacle height: metres, or a fraction of the wheel radius "
                        "with the suffix wr (e.g. 0.25wr)")
    parser.add_argument("--vc", required=True, type=float, metavar="M_S",
                        help="speed held before the crossing, m/s")
    parser.add_argument("--cav", required=True, type=float, metavar="NS_MM",
                        help="front longitudinal damping c_AV, Ns/mm")
    parser.add_argument("--tau", type=float, default=None, metavar="NM",
                        help="constant wheel torque from t1 to t2, N m per wheel "
                        "(default: hold speed)")
    parser.add_argument("--config", default=None, metavar="TOML",
                        help="simulator config overrides ([vehicle], [contact], ...)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--plot", default=None, metavar="FILE.png",
                        help="draw the trial's curves (paper Figures 5-8)")
    parser.add_argument("--frames", default=None, metavar="DIR",
                        help="render snapshots before, at t1, t2 and t3 (paper Figure 1)")
    parser.add_argument("--mdf", default=None, metavar="FILE.mf4",
                        help="write the trial's time series as MDF4 (one channel per signal "
                        "with its unit, the true step times, the factors and metrics in the "
                        "header); needs asammdf (pip install 'surrogate[mdf]')")


def _jsonable(row: dict) -> dict:
    out = {}
    for k, v in row.items():
        if isinstance(v, float) and not math.isfinite(v):
            out[k] = None
        else:
            out[k] = v
    return out


_PLOT_SUFFIXES = (".png", ".svg", ".pdf")


def _check_outputs(args) -> None:
    """Refuse outputs that cannot be written before anything is simulated."""
    from pathlib import Path

    if args.tau is not None and not math.isfinite(args.tau):
        raise InputError(f"--tau must be a finite torque in N m, got {args.tau}; omit it for "
                         "the hold-speed policy")
    if args.plot:
        plot = Path(args.plot)
        if plot.suffix.lower() not in _PLOT_SUFFIXES:
            raise InputError(f"--plot must end in {', '.join(_PLOT_SUFFIXES)}, got "
                             f"{args.plot!r}; pass e.g. trial.png")
        if plot.is_dir():
            raise InputError(f"--plot {args.plot!r} is a directory; name an image file such "
                             "as trial.png")
        _check_dir(plot.parent, "--plot")
    if args.frames:
        _check_dir(Path(args.frames), "--frames")
    if args.mdf is not None:
        from surrogate.sim.mdf import check_mdf_path, require_asammdf

        check_mdf_path(args.mdf, "--mdf")
        require_asammdf("--mdf")


def _check_dir(path, option: str) -> None:
    import os

    probe = path
    while not probe.exists() and probe != probe.parent:
        probe = probe.parent
    if not probe.is_dir() or not os.access(probe, os.W_OK):
        raise InputError(f"{option}: {str(path)!r} is not a writable location; choose a "
                         "directory you can write to")


def run(args) -> int:
    from surrogate.sim import load_sim_config, simulate
    from surrogate.sim.plots import plot_trials, render_frames

    _check_outputs(args)
    cfg = load_sim_config(args.config)
    ho = parse_height(args.ho, cfg.vehicle.wheel_radius_m)
    result = simulate(ho, args.vc, args.cav, args.tau, cfg)
    row = result.row
    if args.plot:
        plot_trials([result], args.plot)
    if args.frames:
        render_frames(result, args.frames)
    if args.mdf is not None:
        from surrogate.sim.mdf import write_mdf

        write_mdf(result.trajectory, args.mdf, row, option="--mdf")
    if args.json:
        sys.stdout.write(json.dumps(_jsonable(row)) + "\n")
    else:
        for k, v in row.items():
            sys.stdout.write(f"{k:22s} {v:.6g}\n" if isinstance(v, float) else f"{k:22s} {v}\n")
    return 0
