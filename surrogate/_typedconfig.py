"""Frozen, typed configuration sections loaded from TOML-like mappings.

A section is a frozen dataclass whose fields carry their rule in
``metadata``: ``range=(low, high)`` (inclusive, ``None`` for open),
``choices=(...)``, ``doc="..."``. :func:`from_mapping` builds a section from
a mapping and reports unknown keys (with a suggestion), wrong types and out
of range values as one-line :class:`~surrogate.errors.InputError` messages.
"""

from __future__ import annotations

import dataclasses
import difflib
import inspect
import math
import numbers
import typing
from collections.abc import Mapping
from typing import Any

from surrogate.errors import InputError

__all__ = [
    "spec", "from_mapping", "to_dict", "check_fields", "replace", "read_toml", "ConfigMapping",
    "typed", "check_types", "tomlable",
]


def spec(default, *, doc: str, range=None, choices=None):  # noqa: A002 - mirrors the rule name
    """Declare a config field with its documentation and rule."""
    meta = {"doc": doc, "range": range, "choices": choices}
    if isinstance(default, (list, dict)):
        raise TypeError("use tuples for sequence defaults")
    return dataclasses.field(default=default, metadata=meta)


def _where(prefix: str, name: str) -> str:
    return f"{prefix}.{name}" if prefix else name


def _fmt(v) -> str:
    return repr(v) if isinstance(v, str) else f"{v}"


def _coerce(value, typ, key: str, source: str):
    origin = typing.get_origin(typ)
    if typ is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise InputError(f"{source}{key} must be a number, got {_fmt(value)}")
        return float(value)
    if typ is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise InputError(f"{source}{key} must be an integer, got {_fmt(value)}")
        return int(value)
    if typ is bool:
        if not isinstance(value, bool):
            raise InputError(f"{source}{key} must be true or false, got {_fmt(value)}")
        return value
    if typ is str:
        if not isinstance(value, str):
            raise InputError(f"{source}{key} must be a string, got {_fmt(value)}")
        return value
    if origin is tuple:
        if not isinstance(value, (list, tuple)):
            raise InputError(f"{source}{key} must be a list, got {_fmt(value)}")
        (inner, *_rest) = typing.get_args(typ)
        return tuple(_coerce(v, inner, key, source) for v in value)
    if origin is typing.Union or str(origin) == "<class 'types.UnionType'>":
        args = [a for a in typing.get_args(typ) if a is not type(None)]
        if value is None:
            return None
        return _coerce(value, args[0], key, source)
    if dataclasses.is_dataclass(typ):
        if not isinstance(value, Mapping):
            raise InputError(f"{source}{key} must be a table, got {_fmt(value)}")
        return from_mapping(typ, value, prefix=key, source=source.removesuffix(": "))
    return value


def _check_rule(f: dataclasses.Field, value, key: str, source: str):
    rng = f.metadata.get("range")
    choices = f.metadata.get("choices")
    values = value if isinstance(value, tuple) else (value,)
    for v in values:
        if isinstance(v, float) and not math.isfinite(v):
            raise InputError(f"{source}{key} must be finite, got {v}")
        if rng is not None and isinstance(v, (int, float)) and v is not None:
            lo, hi = rng
            if (lo is not None and v < lo) or (hi is not None and v > hi):
                lo_s = "-inf" if lo is None else f"{lo:g}"
                hi_s = "inf" if hi is None else f"{hi:g}"
                raise InputError(
                    f"{source}{key} must be in [{lo_s}, {hi_s}], got {v:g}; "
                    f"set it inside that range"
                )
        if choices is not None and v not in choices:
            opts = ", ".join(map(str, choices))
            raise InputError(f"{source}{key} must be one of {opts}, got {_fmt(v)}")


def from_mapping(cls, data: Mapping[str, Any], *, prefix: str = "", source: str = ""):
    """Build section ``cls`` from ``data``; ``source`` prefixes messages (a file name).

    Raises
    ------
    InputError
        Unknown key (with the closest known key), wrong type or value out of range.
    """
    src = f"{source}: " if source else ""
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    kwargs = {}
    for key, value in data.items():
        where = _where(prefix, key)
        if key not in fields:
            close = difflib.get_close_matches(key, list(fields), n=1)
            hint = f"; did you mean {_where(prefix, close[0])!r}?" if close else ""
            known = ", ".join(sorted(fields))
            raise InputError(
                f"{src}unknown key {where!r}{hint} (known keys: {known})"
                if not close
                else f"{src}unknown key {where!r}{hint}"
            )
        kwargs[key] = _coerce(value, hints[key], where, src)
    obj = cls(**kwargs)
    check_fields(obj, prefix=prefix, source=source)
    return obj


def check_fields(obj, *, prefix: str = "", source: str = "") -> None:
    """Check every field of ``obj`` against its declared rule."""
    src = f"{source}: " if source else ""
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        if dataclasses.is_dataclass(value):
            check_fields(value, prefix=_where(prefix, f.name), source=source)
        else:
            _check_rule(f, value, _where(prefix, f.name), src)


def to_dict(obj) -> dict:
    """Plain nested dict of a section (tuples become lists), ready for JSON/TOML."""

    def conv(v):
        if dataclasses.is_dataclass(v):
            return {f.name: conv(getattr(v, f.name)) for f in dataclasses.fields(v)}
        if isinstance(v, tuple):
            return [conv(x) for x in v]
        return v

    return conv(obj)


def replace(obj, **changes):
    """``dataclasses.replace`` followed by the rule check."""
    new = dataclasses.replace(obj, **changes)
    check_fields(new)
    return new


def read_toml(path, what: str = "config file", example: str = "an existing TOML file") -> dict:
    """Parse a TOML file; a missing file or bad syntax is a one-line InputError."""
    import tomllib
    from pathlib import Path

    p = Path(path)
    try:
        return tomllib.loads(p.read_text())
    except (FileNotFoundError, IsADirectoryError):
        raise InputError(f"{what} {str(p)!r} does not exist; pass {example}") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise InputError(f"{p}: not valid TOML ({exc}); fix the syntax") from None


class ConfigMapping:
    """Mixin of the top-level config dataclasses: to and from nested plain dicts."""

    def to_dict(self) -> dict:
        """Nested plain dict (the form written to provenance and TOML)."""
        return to_dict(self)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], *, source: str = ""):
        """Build from a nested mapping; unknown keys and bad values raise InputError."""
        cfg = from_mapping(cls, data, source=source)
        check_fields(cfg, source=source)
        return cfg


def _type_name(typ) -> str:
    origin = typing.get_origin(typ)
    if typ is float:
        return "a number"
    if typ is int:
        return "an integer"
    if typ is bool:
        return "True or False"
    if typ is str:
        return "a string"
    if origin is tuple:
        args = typing.get_args(typ)
        inner = _type_name(args[0]).removeprefix("a ").removeprefix("an ")
        return f"a sequence of {inner}s"
    if _is_optional(typ):
        return _type_name(_optional_arg(typ)) + " or None"
    if dataclasses.is_dataclass(typ):
        return f"a {typ.__name__}"
    return getattr(typ, "__name__", str(typ))


def _is_optional(typ) -> bool:
    origin = typing.get_origin(typ)
    return (origin is typing.Union or str(origin) == "<class 'types.UnionType'>") and \
        type(None) in typing.get_args(typ)


def _optional_arg(typ):
    return next(a for a in typing.get_args(typ) if a is not type(None))


def _got(value) -> str:
    text = repr(value)
    if len(text) > 60:
        text = text[:57] + "..."
    return f"{type(value).__name__} {text}"


def _construct(value, typ, where: str, fix: str):
    """``value`` as field type ``typ`` (ints widened to float, sequences to tuples)."""
    bad = InputError(f"{where} must be {_type_name(typ)}, got {_got(value)}; {fix}")
    if typ is float:
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            raise bad
        return float(value)
    if typ is int:
        if isinstance(value, bool) or not isinstance(value, numbers.Integral):
            raise bad
        return int(value)
    if typ is bool:
        if type(value).__name__ not in ("bool", "bool_"):
            raise bad
        return bool(value)
    if typ is str:
        if not isinstance(value, str):
            raise bad
        return value
    if typing.get_origin(typ) is tuple:
        if isinstance(value, (str, bytes, Mapping)) or not hasattr(value, "__iter__"):
            raise bad
        inner = typing.get_args(typ)[0]
        try:
            return tuple(_construct(v, inner, where, fix) for v in value)
        except InputError:
            raise bad from None
    if _is_optional(typ):
        return None if value is None else _construct(value, _optional_arg(typ), where, fix)
    if dataclasses.is_dataclass(typ):
        if not isinstance(value, typ):
            raise InputError(
                f"{where} must be a {typ.__name__}, got {_got(value)}; pass "
                f"{typ.__name__}(...), or build the whole config from a mapping with "
                "from_dict"
            )
        return value
    return value


def check_types(obj) -> None:
    """Check (and normalise) the type of every field of ``obj`` against its annotation.

    Integers are widened to float and sequences become tuples; anything else
    of the wrong type raises a one-line :class:`~surrogate.errors.InputError`.
    """
    cls = type(obj)
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        default = _default_text(f)
        fix = f"pass {_type_name(hints[f.name])}" + (
            f" such as the default {default}" if default and not default.endswith("()") else "")
        new = _construct(value, hints[f.name], f"{cls.__name__}.{f.name}", fix)
        if new is not value:
            object.__setattr__(obj, f.name, new)


def _default_text(f: dataclasses.Field) -> str:
    if f.default is not dataclasses.MISSING:
        d = f.default
        if isinstance(d, tuple) and len(d) > 6:
            return f"({', '.join(map(repr, d[:3]))}, ..., {d[-1]!r})"
        return repr(d)
    if f.default_factory is not dataclasses.MISSING:
        return f"{f.default_factory.__name__}()"
    return ""


def _rule_text(f: dataclasses.Field) -> str:
    rng, choices = f.metadata.get("range"), f.metadata.get("choices")
    if choices is not None:
        return "One of " + ", ".join(f"``{c!r}``" for c in choices) + "."
    if rng is not None:
        lo, hi = rng
        return f"In [{'-inf' if lo is None else f'{lo:g}'}, {'inf' if hi is None else f'{hi:g}'}]."
    return ""


def _param_type(typ) -> str:
    origin = typing.get_origin(typ)
    if origin is tuple:
        return f"tuple of {_param_type(typing.get_args(typ)[0])}"
    if _is_optional(typ):
        return f"{_param_type(_optional_arg(typ))} or None"
    if dataclasses.is_dataclass(typ):
        return typ.__name__
    return getattr(typ, "__name__", str(typ))


class _Shown:
    """A default as it reads in a signature (``GridConfig()`` for a default factory)."""

    def __init__(self, text: str):
        self.text = text

    def __repr__(self) -> str:
        return self.text


def typed(cls):
    """Class decorator of a frozen config dataclass: typed construction, documented fields.

    Constructing the class checks every field against its annotation before
    any other check of the class (:func:`check_types`), and the docstring
    gains a numpydoc ``Parameters`` section written from the fields'
    ``spec(doc=...)``, rule and default.
    """
    post = cls.__dict__.get("__post_init__")
    if post is None and not hasattr(cls, "__post_init__"):
        init = cls.__init__

        def __init__(self, *args, **kwargs):
            init(self, *args, **kwargs)
            check_types(self)

        __init__.__signature__ = inspect.signature(init)
        __init__.__doc__ = init.__doc__
        cls.__init__ = __init__
    else:
        post = post or cls.__post_init__

        def __post_init__(self):
            check_types(self)
            post(self)

        cls.__post_init__ = __post_init__
    hints = typing.get_type_hints(cls)
    params = [inspect.Parameter(f.name, inspect.Parameter.KEYWORD_ONLY if f.kw_only else
                                inspect.Parameter.POSITIONAL_OR_KEYWORD,
                                default=_Shown(_default_text(f)))
              for f in dataclasses.fields(cls)]
    cls.__signature__ = inspect.Signature(params)
    lines = [inspect.cleandoc(cls.__doc__ or ""), "", "Parameters", "----------"]
    for f in dataclasses.fields(cls):
        lines.append(f"{f.name} : {_param_type(hints[f.name])}, default {_default_text(f)}")
        doc = f.metadata.get("doc")
        if not doc and dataclasses.is_dataclass(hints[f.name]):
            first = inspect.cleandoc(hints[f.name].__doc__ or "").split("\n")[0]
            doc = f"The ``[{f.name}]`` table: {first[0].lower()}{first[1:]}"
        lines.append(f"    {' '.join((doc, _rule_text(f))).strip()}")
    cls.__doc__ = "\n".join(lines) + "\n"
    return cls


def tomlable(obj):
    """``obj`` without the ``None`` values TOML cannot hold."""
    if isinstance(obj, dict):
        return {k: tomlable(v) for k, v in obj.items() if v is not None}
    if isinstance(obj, (list, tuple)):
        return [tomlable(v) for v in obj]
    return obj
