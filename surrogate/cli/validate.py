"""``surrogate validate FITS.json HELDOUT.csv``: accuracy on held-out trials."""

from __future__ import annotations

import argparse

from surrogate.cli.fit import format_table

NAME = "validate"
HELP = (
    "Validate fitted surfaces on held-out trials: RMSE and normalised RMSE per metric "
    "(and per band of heights), printed and written to CSV."
)
ORDER = 35


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare the options of ``surrogate validate``."""
    parser.add_argument("fits", help="FITS.json written by `surrogate fit`")
    parser.add_argument("heldout", help="held-out dataset CSV, one row per trial")
    parser.add_argument("--out", metavar="CSV",
                        help="output table (default: FITS.validation.csv next to FITS.json)")


def run(args: argparse.Namespace) -> int:
    """Predict the held-out trials, print and write the table."""
    from pathlib import Path

    from surrogate.stages import validate_fits, validation_path

    out = Path(args.out) if args.out else validation_path(args.fits)
    table, counts = validate_fits(args.fits, args.heldout, out=out)
    print(f"Held-out trials: {counts['n_rows']}; excluded {counts['n_failed']} failed and "
          f"{counts['n_outside']} outside the fitted heights")
    shown = table.copy()
    shown["ho"] = [
        "all" if lo != lo else (f"{1000 * lo:.2f}" if lo == hi else
                                f"{1000 * lo:.2f}-{1000 * hi:.2f}")
        for lo, hi in zip(shown.ho_low_m, shown.ho_high_m, strict=True)
    ]
    print(format_table(shown, [
        ("metric", "metric", "s"), ("ho", "hO mm", "s"), ("n", "n", "d"),
        ("rmse", "rmse", ".4g"), ("nrmse", "nrmse", ".4f"), ("mae", "mae", ".4g"),
        ("bias", "bias", ".3g"), ("coverage95", "cover95", ".3f"),
    ]))
    print(f"Wrote {out}")
    return 0
