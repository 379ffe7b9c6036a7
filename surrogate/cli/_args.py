"""Argument types shared by the subcommands, and options declared by the library.

An option that sets a field of a stage's options object takes its default and
its help from the field's declaration (:func:`surrogate._typedconfig.spec`),
so that ``--help`` shows what the library does when the option is left out.
"""

from __future__ import annotations

import argparse
import dataclasses

__all__ = ["positive_int", "declared", "declared_default", "declared_help", "add_quiet",
           "add_jobs", "add_scheduler", "QUIET_HELP"]

#: The help of ``--quiet``, the same for every subcommand.
QUIET_HELP = ("no progress bars and no summary on stdout; files, warnings and errors as "
              "without it (default: progress bars when stderr is a terminal)")


def positive_int(text: str) -> int:
    """An argparse type: an integer of at least 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {value}")
    return value


def declared(cls, name: str) -> dataclasses.Field:
    """The declaration of field ``name`` of the options dataclass ``cls``."""
    for f in dataclasses.fields(cls):
        if f.name == name:
            return f
    raise KeyError(f"{cls.__name__} has no field {name!r}")


def declared_default(cls, name: str):
    """The default value of field ``name`` of ``cls``.

    Examples
    --------
    >>> from surrogate.stages.fit import FitOptions
    >>> declared_default(FitOptions, "cv_folds")
    5
    """
    f = declared(cls, name)
    return f.default if f.default is not dataclasses.MISSING else f.default_factory()


def _shown(value) -> str:
    if isinstance(value, bool):
        return "on" if value else "off"
    if isinstance(value, tuple):
        return ",".join(_shown(v) for v in value) if value else "none"
    if isinstance(value, float):
        return f"{value:g}"
    return str(value)


def declared_help(cls, name: str, *, doc: str | None = None, default: bool = True) -> str:
    """Help text of the option that sets field ``name`` of ``cls``: its documentation
    (or ``doc``) and, with ``default``, its default (a ``None`` default is left to
    the documentation to explain).

    Examples
    --------
    >>> from surrogate.stages.fit import FitOptions
    >>> declared_help(FitOptions, "cv_folds")
    'folds of the k-fold cross-validation (default 5)'
    """
    text = (doc or declared(cls, name).metadata["doc"]).rstrip(".")
    if text[1:2].islower():  # a sentence, not a name such as MODULE:NAME or hO
        text = text[:1].lower() + text[1:]
    value = declared_default(cls, name)
    if default and value is not None:
        text += f" (default {_shown(value)})"
    return text.replace("%", "%%")


def add_quiet(parser: argparse.ArgumentParser) -> None:
    """Declare ``--quiet``/``-q`` (:data:`QUIET_HELP`)."""
    parser.add_argument("--quiet", "-q", action="store_true", help=QUIET_HELP)


def add_jobs(parser: argparse.ArgumentParser, *, type=positive_int, default=None,
             more: str = "") -> None:
    """Declare ``--jobs N``, worded as :class:`~surrogate.stages.DoeOptions` declares it,
    with ``more`` (what a missing option means here) and the cores of this machine."""
    import os

    from surrogate.stages.doe import DoeOptions

    parser.add_argument("--jobs", type=type, default=default, metavar="N",
                        help=declared_help(DoeOptions, "jobs") + more
                        + f"; {os.cpu_count()} cores here")


def add_scheduler(parser: argparse.ArgumentParser, *, default=None, more: str = "") -> None:
    """Declare ``--scheduler ADDRESS``, worded as :class:`~surrogate.stages.DoeOptions`
    declares it, with ``more``."""
    from surrogate.stages.doe import DoeOptions

    parser.add_argument("--scheduler", default=default, metavar="ADDRESS",
                        help=declared_help(DoeOptions, "scheduler") + more
                        + "; needs pip install 'surrogate[dask]'")
