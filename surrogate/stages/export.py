"""The export stage: a table as CSV, JSON, C99, DCM, A2L or MATLAB for embedded controllers."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from surrogate._typedconfig import ConfigMapping, check_fields, spec
from surrogate.errors import InputError
from surrogate.export import FORMATS
from surrogate.export.target import TARGETS

__all__ = ["ExportOptions", "write_exports"]


@dataclass(frozen=True)
class ExportOptions(ConfigMapping):
    """Options of :func:`write_exports`."""

    formats: tuple[str, ...] = spec(("csv", "json", "c", "dcm"),
                                    doc="Formats to write (mat also writes the fitted "
                                        "surfaces when fits are given).", choices=FORMATS)
    prefix: str = spec("crossing", doc="Prefix of the C and DCM files and of their "
                                       "symbols.")
    target: str | None = spec(None, doc="Compile the C exports for this target (host, "
                                        "cortex-m4 or cortex-m0) into an image in the export "
                                        "folder whose symbols give the A2L's addresses; "
                                        "none: no build.")

    def __post_init__(self):
        object.__setattr__(self, "formats", tuple(dict.fromkeys(self.formats)))
        check_fields(self)
        if self.target is not None and self.target not in TARGETS:
            raise InputError(f"[export] target must be one of {', '.join(TARGETS)}, got "
                             f"{self.target!r}; pick one or leave target out")


def write_exports(table, out_dir, options: ExportOptions | None = None, *, elf=None,
                  fits=None) -> list[Path]:
    """Write ``table`` in every format of the options into ``out_dir``.

    Parameters
    ----------
    table : CrossingTable, str or Path
        The table, or its CSV written by :func:`optimise_fits`.
    out_dir : str or Path
        Output directory (created if needed).
    options : ExportOptions, optional
        Formats and prefix (default: csv, json, c and dcm, prefix ``crossing``).
    elf : str or Path, optional
        Linked firmware image whose symbols give the A2L's ECU addresses
        (with ``options.target``, the image built here gives them instead).
    fits : FitSet-like, str or Path, optional
        Fits (or their JSON) whose surfaces the ``mat`` export writes as
        MATLAB functions.

    Returns
    -------
    list of Path
        The files written, in the order of the formats, then the image built
        for ``options.target`` (:func:`~surrogate.export.target.image_name`).

    Raises
    ------
    InputError
        Unknown format, a table that cannot be exported, ``elf`` without the
        a2l format or ``fits`` without mat, an output file that is one of the
        inputs, a target without its compiler or without a C format, a
        target with ``elf``: before any file is written.
    """
    from surrogate.export import export_table

    opts = options or ExportOptions()
    for given, option, fmt in ((elf, "--elf", "a2l"), (fits, "--fits", "mat")):
        if given is not None and fmt not in opts.formats:
            raise InputError(f"{option} is read only by the {fmt} format, which is not among "
                             f"the formats ({', '.join(opts.formats)}); add {fmt} or leave "
                             f"{option} out")
    inputs = {"TABLE": table if isinstance(table, (str, Path)) else None,
              "--elf": elf, "--fits": fits if isinstance(fits, (str, Path)) else None}
    if inputs["TABLE"] is not None:
        from surrogate.crossing_table import read_table

        inputs["table metadata"] = Path(table).with_suffix(".meta.json")
        table = read_table(table)
    addresses = None
    if elf is not None and opts.target is not None:
        raise InputError(f"--elf and [export] target = {opts.target!r} both give the A2L's "
                         "addresses; pass one of them")
    if elf is not None:
        from surrogate.export.a2l import elf_addresses

        addresses = elf_addresses(elf)
    if isinstance(fits, (str, Path)):
        from surrogate.optimise import load_fits

        fits = load_fits(fits)
    image = None
    if opts.target is not None:
        image, addresses = _build_image(table, opts)
    _refuse_inputs(table, out_dir, opts, inputs, addresses=addresses, fits=fits)
    paths = export_table(table, out_dir, dict.fromkeys(opts.formats), prefix=opts.prefix,
                         addresses=addresses, fits=fits)
    if image is not None:
        from surrogate._atomic import write_set
        from surrogate.export.target import image_name

        paths += write_set({Path(out_dir) / image_name(opts.target, opts.prefix): image})
    return paths


def _build_image(table, opts: ExportOptions):
    """The image of the table's C exports built for ``opts.target``, and its symbols (a2l only)."""
    import tempfile

    from surrogate.crossing_table import check_table
    from surrogate.export import FORMAT_FILES
    from surrogate.export.target import build_target, target_compiler

    target_compiler(opts.target)  # no compiler: say so before building anything
    c_formats = [f for f in opts.formats if f in ("c", "cint")]
    if not c_formats:
        raise InputError(f"[export] target = {opts.target!r} compiles the C exports, but the "
                         f"formats ({', '.join(opts.formats)}) hold neither c nor cint; add "
                         "c or cint, or leave target out")
    check_table(table)
    sources = {}
    for f in c_formats:
        sources.update(FORMAT_FILES[f](table, opts.prefix))
    image = build_target(opts.target, sources, opts.prefix)
    if "a2l" not in opts.formats:
        return image, None
    from surrogate.export.a2l import elf_addresses
    from surrogate.export.target import image_name

    with tempfile.TemporaryDirectory(prefix="surrogate-image-") as d:
        path = Path(d, image_name(opts.target, opts.prefix))
        path.write_bytes(image)
        return image, elf_addresses(path)


def _refuse_inputs(table, out_dir, opts: ExportOptions, inputs: dict, **kwargs) -> None:
    """Refuse an output folder where a file a format writes is one of the inputs."""
    from surrogate._paths import refuse_overwrite, same_file
    from surrogate.export import FORMAT_FILES

    inputs = {k: v for k, v in inputs.items() if v is not None}
    out = Path(out_dir)
    if not any(same_file(Path(p).parent, out) for p in inputs.values()):
        return  # no input lies in the output folder: no name needs building
    from surrogate.crossing_table import check_table

    check_table(table)
    for f in opts.formats:
        for name in FORMAT_FILES[f](table, opts.prefix, **kwargs):
            refuse_overwrite({f"the {f} export's file": out / name}, inputs,
                             fix="choose another --out folder or --prefix")
