"""The export formats and the writer of a table's files.

:data:`FORMAT_FILES` maps each format name to the function that returns its
files (name -> text, or bytes for ``.mat`` and ``.fmu``) for a table and a symbol prefix.
Every writer returns the paths it wrote; files are written to a temporary
name and moved into place, so nothing is left half-written on an error, and
:func:`export_table` writes its whole set of files together or not at all.
A table is checked (:func:`surrogate.checks.check_table`) before anything
is generated; text from its metadata reaches the output only if it is a
whitelisted identifier (:func:`surrogate.checks.safe_text`).
"""

from __future__ import annotations

from os import PathLike
from pathlib import Path

import surrogate.export.a2l as a2l
import surrogate.export.cfloat as cfloat
import surrogate.export.cint as cint
import surrogate.export.csv_export as csv_export
import surrogate.export.dcm as dcm
import surrogate.export.fmu as fmu
import surrogate.export.json_export as json_export
import surrogate.export.matlab as matlab
from surrogate._atomic import write_set
from surrogate.crossing_table import check_table, fallbacks
from surrogate.errors import InputError
from surrogate.export.json_export import JSON_SCHEMA_VERSION

__all__ = ["FORMATS", "FORMAT_FILES", "write_csv", "write_json", "write_c", "write_dcm",
           "export_table", "JSON_SCHEMA_VERSION", "fallbacks"]

#: Format name -> ``files(table, prefix, *, addresses=None, fits=None)``: file name -> content.
FORMAT_FILES = {
    "csv": csv_export.files,
    "json": json_export.files,
    "c": cfloat.files,
    "cint": cint.files,
    "dcm": dcm.files,
    "a2l": a2l.files,
    "mat": matlab.files,
    "fmu": fmu.files,
}
FORMATS = tuple(FORMAT_FILES)


def _write(fmt: str, table, out, prefix: str = "crossing") -> list[Path]:
    return write_set({Path(out) / n: t for n, t in FORMAT_FILES[fmt](table, prefix).items()})


def write_csv(table, out: Path) -> list[Path]:
    """Matrices ``crossing_cav.csv``, ``crossing_tau.csv``, ... (rows vc, columns hO)."""
    return _write("csv", table, out)


def write_json(table, out: Path) -> list[Path]:
    """``crossing_table.json``."""
    return _write("json", table, out)


def write_c(table, out: Path, prefix: str = "crossing") -> list[Path]:
    """``<prefix>_table.h`` and ``<prefix>_table.c``."""
    return _write("c", table, out, prefix)


def write_dcm(table, out: Path, prefix: str = "crossing") -> list[Path]:
    """``<prefix>_table.dcm``."""
    return _write("dcm", table, out, prefix)


def export_table(table, out_dir, formats, prefix: str = "crossing", *, addresses=None,
                 fits=None) -> list[Path]:
    """Write ``table`` in every format of ``formats`` into ``out_dir`` (created if needed).

    The arguments come in the order of
    :func:`~surrogate.stages.export.write_exports`: the table, where to
    write, then what to write.

    ``addresses`` (symbol -> ECU address, e.g. from :func:`~surrogate.export.a2l.elf_addresses`)
    fills the A2L's addresses; ``fits`` adds the fitted surfaces as MATLAB
    functions to the ``mat`` export.

    Examples
    --------
    >>> import tempfile
    >>> from surrogate.optimise import demo_fits, optimise_table, OptimiseConfig
    >>> from surrogate.optimise.config import GridConfig
    >>> cfg = OptimiseConfig(grid=GridConfig(vc_m_s=(3.0, 9.0, 15.0), ho_pct_wr=(25.0, 100.0)))
    >>> table = optimise_table(demo_fits(), cfg)
    >>> with tempfile.TemporaryDirectory() as d:
    ...     sorted(p.name for p in export_table(table, d, ["json", "c"]))
    ['crossing_table.c', 'crossing_table.h', 'crossing_table.json']
    """
    if not isinstance(out_dir, (str, PathLike)):
        raise InputError(f"export_table takes (table, out_dir, formats): out_dir must be a "
                         f"folder path, got {type(out_dir).__name__} {out_dir!r}; pass the "
                         "folder before the formats")
    formats = [formats] if isinstance(formats, str) else list(formats)
    for f in formats:
        if f not in FORMAT_FILES:
            raise InputError(f"export format must be one of {', '.join(FORMATS)}, got {f!r}")
    if not formats:
        raise InputError(f"give at least one export format ({', '.join(FORMATS)})")
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise InputError(f"--out {str(out)!r} is a file; pass a directory")
    check_table(table)
    # build every file first, then write them as one set: an error leaves no file behind
    # and an earlier export in the same folder untouched
    texts = {}
    for f in dict.fromkeys(formats):
        texts.update(FORMAT_FILES[f](table, prefix, addresses=addresses, fits=fits))
    created = [p for p in (out, *out.parents) if not p.exists()]
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"cannot create the output folder {str(out)!r} ({exc.strerror}); "
                         "choose a writable location") from None
    try:
        return write_set({out / name: text for name, text in texts.items()})
    except InputError:
        for p in created:  # innermost first: leave no folder behind either
            try:
                p.rmdir()
            except OSError:
                break
        raise
