"""``surrogate export``: a table as CSV matrices, JSON, C99 or DCM for embedded controllers."""

from __future__ import annotations

from surrogate.errors import InputError

NAME = "export"
HELP = ("Export a table (from 'surrogate optimise') as CSV, JSON, C99 (float, int16 storage or "
        "integer-only), DCM, A2L or MATLAB.")
ORDER = 50


def add_arguments(parser) -> None:
    """Declare the options of ``surrogate export`` (defaults: :class:`ExportOptions`)."""
    from surrogate.cli._args import declared, declared_default, declared_help
    from surrogate.stages.export import ExportOptions

    choices = declared(ExportOptions, "formats").metadata["choices"]
    parser.add_argument("table", metavar="TABLE.csv", help="table written by 'surrogate optimise'")
    parser.add_argument("--format", action="append", metavar="FORMAT",
                        help=declared_help(ExportOptions, "formats") + f"; one of "
                        f"{', '.join(choices)} (repeat or comma-separate for several)")
    parser.add_argument("--out", required=True, metavar="DIR", help="output directory")
    parser.add_argument("--prefix", default=declared_default(ExportOptions, "prefix"),
                        help=declared_help(ExportOptions, "prefix"))
    parser.add_argument("--elf", metavar="FIRMWARE.elf",
                        help="a2l: take the ECU addresses of the tables from this linked image "
                        "(default: addresses 0, to be filled in from the SYMBOL_LINKs)")
    parser.add_argument("--target", choices=("host", "cortex-m4", "cortex-m0"),
                        default=declared_default(ExportOptions, "target"),
                        help=declared_help(ExportOptions, "target"))
    parser.add_argument("--fits", metavar="FITS.json",
                        help="mat: also write the fitted surfaces as MATLAB functions")


def run(args) -> int:
    from surrogate.export import FORMATS
    from surrogate.stages import ExportOptions, write_exports

    formats = []
    for f in args.format or ():
        formats += [x.strip().lower() for x in f.split(",") if x.strip()]
    for f in formats:
        if f not in FORMATS:
            raise InputError(f"--format must be one of {', '.join(FORMATS)}, got {f!r}")
    options = ExportOptions(prefix=args.prefix, target=args.target,
                            **({"formats": tuple(formats)} if formats else {}))
    paths = write_exports(args.table, args.out, options, elf=args.elf, fits=args.fits)
    print("wrote " + ", ".join(str(p) for p in paths))
    return 0
