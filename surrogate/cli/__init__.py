"""Command-line interface: ``surrogate SUBCOMMAND ...``.

Each subcommand lives in a module of this package that defines ``NAME``,
``HELP``, ``ORDER``, ``add_arguments(parser)`` and ``run(args) -> int``. Every
subcommand has ``--quiet`` (declared here, worded alike); a module that sets
``OWN_QUIET = True`` honours it itself, the others' standard output is dropped.
Every ``--help`` ends with an example (:mod:`surrogate.cli._examples`). The
CLI parses, calls the library (the stage functions of :mod:`surrogate.stages`),
prints, and turns :class:`surrogate.errors.InputError` into a one-line message
and exit code 2. Nothing else in the package imports it.

The subcommand modules import the library inside their functions, and
:func:`main` adds a subcommand's arguments only once it is chosen, so that
``surrogate --help`` imports no numerical library.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import os
import pkgutil
import re
import sys
import textwrap

from surrogate import __version__
from surrogate.cli._args import add_quiet
from surrogate.cli._examples import epilog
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
        p = sub.add_parser(mod.NAME, help=mod.HELP, description=textwrap.fill(mod.HELP, 79),
                           epilog=epilog(mod.NAME),
                           formatter_class=argparse.RawDescriptionHelpFormatter)
        add_quiet(p)
        if lazy:
            sub.pending[mod.NAME] = mod.add_arguments
        else:
            mod.add_arguments(p)
        p.set_defaults(_run=mod.run, _own_quiet=getattr(mod, "OWN_QUIET", False))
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


#: Options and arguments that name a file or directory (an empty one would mean '.').
_PATH_OPTIONS = ("out", "store", "config", "figures", "sim_config", "fits", "plot", "frames",
                 "table", "data", "heldout", "design", "study")


def _check_path_options(args) -> None:
    from surrogate._paths import check_path_text

    for name in _PATH_OPTIONS:
        value = getattr(args, name, None)
        if isinstance(value, str):
            option = name.upper() if name in ("table", "data", "heldout", "design", "study") \
                else "--" + name.replace("_", "-")
            check_path_text(value, option)


def _silence_stdout() -> None:
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):
        pass


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``surrogate`` console script."""
    import logging

    logging.basicConfig(level=logging.WARNING, format="%(levelname)s: %(message)s")
    parser = build_parser(lazy=True)
    args = parser.parse_args(_join_negative_values(sys.argv[1:] if argv is None else argv))
    try:
        _check_path_options(args)
        if args.quiet and not args._own_quiet:
            with open(os.devnull, "w") as devnull, contextlib.redirect_stdout(devnull):
                return int(args._run(args) or 0)
        return int(args._run(args) or 0)
    except InputError as exc:
        sys.stderr.write(f"surrogate: error: {exc}\n")
        return 2
    except BrokenPipeError:  # the reader went away (`... | head -1`): not an error of ours
        _silence_stdout()
        return 141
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
