"""Command-line interface: ``surrogate SUBCOMMAND ...``.

Each subcommand lives in a module of this package that defines ``NAME``,
``HELP``, ``ORDER``, ``add_arguments(parser)`` and ``run(args) -> int``. The
CLI parses, calls the library (the stage functions of :mod:`surrogate.stages`),
prints, and turns :class:`surrogate.errors.InputError` into a one-line message
and exit code 2. Nothing else in the package imports it.

The subcommand modules import the library inside their functions, and
:func:`main` adds a subcommand's arguments only once it is chosen, so that
``surrogate --help`` imports no numerical library.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import re
import sys

from surrogate import __version__
from surrogate.errors import InputError

__all__ = ["main", "build_parser"]


def _subcommand_modules():
    mods = []
    for info in pkgutil.iter_modules(__path__):
        if info.name.startswith("_"):
            continue
        mods.append(importlib.import_module(f"{__name__}.{info.name}"))
    return sorted(mods, key=lambda m: (m.ORDER, m.NAME))


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit code 2, no usage dump
        sys.stderr.write(f"surrogate: error: {message}\n")
        raise SystemExit(2)


class _LazySubParsers(argparse._SubParsersAction):
    """Subcommands whose arguments are added when the subcommand is chosen."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.pending = {}

    def __call__(self, parser, namespace, values, option_string=None):
        add = self.pending.pop(values[0], None)
        if add is not None:
            add(self.choices[values[0]])
        super().__call__(parser, namespace, values, option_string)


def build_parser(*, lazy: bool = False) -> argparse.ArgumentParser:
    """Return the argument parser of the ``surrogate`` command.

    With ``lazy``, a subcommand's arguments (and the imports their help
    needs) are added only when the parser meets that subcommand.
    """
    parser = _Parser(
        prog="surrogate",
        description="Obstacle-crossing surrogates: simulate, run DoE campaigns, fit "
        "response surfaces, optimise and export lookup tables.",
    )
    parser.add_argument("--version", action="version", version=f"surrogate {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser,
                                action=_LazySubParsers)
    sub.required = True
    for mod in _subcommand_modules():
        p = sub.add_parser(mod.NAME, help=mod.HELP, description=mod.HELP)
        if lazy:
            sub.pending[mod.NAME] = mod.add_arguments
        else:
            mod.add_arguments(p)
        p.set_defaults(_run=mod.run)
    return parser


_NEGATIVE = re.compile(r"^-[0-9.]")


def _join_negative_values(argv: list[str]) -> list[str]:
    """``--weights -1,1,1`` -> ``--weights=-1,1,1``: argparse would take a value that
    starts with '-' but is not a plain number for an option, and never reach the
    rule that explains what is wrong with it."""
    out = []
    i = 0
    while i < len(argv):
        tok = argv[i]
        if (tok.startswith("--") and "=" not in tok and i + 1 < len(argv)
                and _NEGATIVE.match(argv[i + 1])):
            out.append(f"{tok}={argv[i + 1]}")
            i += 2
            continue
        out.append(tok)
        i += 1
    return out


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``surrogate`` console script."""
    import logging

    logging.basicConfig(level=logging.WARNING, format="%(levelname)s: %(message)s")
    parser = build_parser(lazy=True)
    args = parser.parse_args(_join_negative_values(sys.argv[1:] if argv is None else argv))
    try:
        return int(args._run(args) or 0)
    except InputError as exc:
        sys.stderr.write(f"surrogate: error: {exc}\n")
        return 2
    except OSError as exc:  # an output or input path the system refuses
        where = f"{exc.filename}: " if getattr(exc, "filename", None) else ""
        reason = exc.strerror or str(exc)
        sys.stderr.write(f"surrogate: error: {where}{reason}; choose a readable input and a "
                         "writable output location\n")
        return 2
    except KeyboardInterrupt:
        sys.stderr.write("surrogate: interrupted\n")
        return 130


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
