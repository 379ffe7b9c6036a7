"""Study files: one TOML from the DoE to the report.

A study names its run directory and gives one table per stage::

    [study]
    name = "paper"
    run_dir = "runs/paper"          # relative to the working directory

    [doe]
    design = "paper"                # a named design or a design TOML (relative to this file)
    heldout = "designs/heldout.toml"  # optional held-out design for validation
    campaign = "designs/torque_campaign.toml"  # optional torque campaign, fitted too

    [simulator]                     # SimConfig overrides: [simulator.vehicle] ...
    [flight]                        # the landing law: enabled, tuned on crossings
    [fit]                           # surrogate fit options
    [optimise]                      # the optimiser config (as for surrogate optimise --config)
    [export]                        # formats, symbol prefix, build target
    [verify]                        # closed-loop verification: surrogate.verify.VerifyOptions
    [report]                        # the trial drawn in the manner of Figures 5-8
    [refine]                        # optional rounds of trials where the closed loop is
                                    # wrong: surrogate.stages.RefineOptions

A stage's table is that stage's options: ``[fit]`` takes every key of
:class:`~surrogate.stages.FitOptions`, ``[export]`` every key of
:class:`~surrogate.stages.ExportOptions`, and ``[doe]``, beside the designs
the study simulates, every key of :class:`~surrogate.stages.DoeOptions`. A
key left out takes its stage's default, except where :data:`STUDY_DEFAULTS`
declares a study's own. ``[simulator]`` and ``[optimise]`` are checked by
their own loaders; the optimiser's grid takes the simulated vehicle's wheel
radius, and a study whose ``[optimise.grid] wheel_radius_m`` differs from it
is refused.

Unknown keys, wrong types and values out of range are one-line errors that
name the file and the key.
"""

from __future__ import annotations

import dataclasses
import difflib
import typing
from dataclasses import dataclass, field
from pathlib import Path

from surrogate._typedconfig import from_mapping, read_toml, spec, to_dict
from surrogate.errors import InputError
from surrogate.stages.doe import DoeOptions
from surrogate.stages.export import ExportOptions
from surrogate.stages.fit import FitOptions
from surrogate.stages.flight import FlightOptions
from surrogate.stages.refine import RefineOptions
from surrogate.verify import VerifyOptions

__all__ = ["Study", "load_study", "STUDY_DEFAULTS", "DoeSection", "ReportSection"]

#: The keys whose default in a study differs from its stage's, by section: a
#: study's table goes on a vehicle, so its fits keep the predicted energy change
#: and contact duration non-negative over the design box, and its closed-loop
#: check runs the exported C (software in the loop).
STUDY_DEFAULTS = {"fit": {"nonnegative": ("delta_ec_j", "cdwo_s")}, "verify": {"sil": True}}


@dataclass(frozen=True)
class StudySection:
    """The ``[study]`` table: the study's name and run directory."""

    name: str = spec("study", doc="Name of the study (used in the report).")
    run_dir: str = spec("runs/study", doc="Run directory, relative to the working directory.")
    description: str = spec("", doc="One-line description shown in the report.")


@dataclass(frozen=True)
class DoeSection:
    """The ``[doe]`` table: the designs a study simulates, and how their trials run.

    Its keys other than ``design``, ``heldout`` and ``campaign`` are those of
    :class:`~surrogate.stages.DoeOptions`; they are kept in ``options``.
    """

    design: str = spec("paper", doc="A named design (paper) or a design TOML file.")
    heldout: str = spec("", doc="Optional held-out design TOML, simulated for validation.")
    campaign: str = spec("", doc="Optional torque campaign (design TOML): its trials are "
                                 "fitted together with the design's (torque-aware models, "
                                 "outcome classifiers, a torque policy per cell).")
    options: DoeOptions = field(default_factory=DoeOptions)

    def to_dict(self) -> dict:
        """The table as a study file holds it: the designs, then the options' keys."""
        designs = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)
                   if f.name != "options"}
        return {**designs, **self.options.to_dict()}


@dataclass(frozen=True)
class ReportSection:
    """The ``[report]`` table: the trials drawn in the manner of Figures 5-8."""

    trial_ho_wr: float = spec(0.25, doc="hO (fraction of wheel radius) of the drawn trials.",
                              range=(0.01, 2.0))
    trial_vc_m_s: float = spec(12.0, doc="vc of the drawn trials (m/s).", range=(0.1, 30.0))
    trial_cav_ns_mm: tuple[float, ...] = spec(
        (0.4, 1.6, 6.4), doc="c_AV values of the drawn trials (Ns/mm).", range=(0.001, 100.0))


def _default(key: str):
    """Section ``key`` of a study that leaves its table out."""
    return _SECTIONS[key](**STUDY_DEFAULTS.get(key, {}))


@dataclass(frozen=True)
class Study:
    """A parsed study file (sections are validated; simulator and optimiser
    tables are validated by their own loaders)."""

    path: Path
    study: StudySection = field(default_factory=StudySection)
    doe: DoeSection = field(default_factory=DoeSection)
    flight: FlightOptions = field(default_factory=FlightOptions)
    fit: FitOptions = field(default_factory=lambda: _default("fit"))
    export: ExportOptions = field(default_factory=ExportOptions)
    verify: VerifyOptions = field(default_factory=lambda: _default("verify"))
    report: ReportSection = field(default_factory=ReportSection)
    simulator: dict = field(default_factory=dict)
    optimise: dict = field(default_factory=dict)
    refine: RefineOptions | None = None

    @property
    def run_dir(self) -> Path:
        """The run directory, relative to the working directory."""
        return Path(self.study.run_dir)

    @property
    def optimise_config(self):
        """The ``[optimise]`` table as the optimiser's :class:`~surrogate.OptimiseConfig`."""
        from surrogate.optimise.config import OptimiseConfig

        return OptimiseConfig.from_dict(self.optimise)

    def tables(self) -> dict:
        """Every typed section, resolved, as the plain tables of a study file."""
        tables = {name: getattr(self, name).to_dict() if hasattr(getattr(self, name), "to_dict")
                  else to_dict(getattr(self, name)) for name in _SECTIONS}
        return tables if self.refine is None else {**tables, "refine": self.refine.to_dict()}

    def resolve(self, relative: str) -> str:
        """A design reference: a named design stays a name, a file is made absolute."""
        if not relative or relative in _named_designs():
            return relative
        p = Path(relative)
        return str(p if p.is_absolute() else (self.path.parent / p).resolve())


def _named_designs():
    from surrogate.doe import NAMED_DESIGNS

    return NAMED_DESIGNS


_SECTIONS = {"study": StudySection, "doe": DoeSection, "flight": FlightOptions, "fit": FitOptions,
             "export": ExportOptions, "verify": VerifyOptions, "report": ReportSection}
_RAW = ("simulator", "optimise")
#: Sections a study may leave out altogether (None when absent).
_OPTIONAL = {"refine": RefineOptions}


def _unknown(key: str, name: str, known: list[str], source: str) -> InputError:
    where = f"{key}.{name}"
    close = difflib.get_close_matches(name, known, n=1)
    if close:
        return InputError(f"{source}: unknown key {where!r}; did you mean '{key}.{close[0]}'?")
    return InputError(f"{source}: unknown key {where!r} (known keys: {', '.join(sorted(known))})")


def _section(key: str, table: dict, source: str):
    """Section ``key`` from its table over the study's defaults.

    A field of the section that is itself an options dataclass (``[doe]``'s
    ``options``) takes its keys from the same table.
    """
    cls = _SECTIONS[key]
    hints = typing.get_type_hints(cls)
    nested = next((f.name for f in dataclasses.fields(cls)
                   if dataclasses.is_dataclass(hints[f.name])), None)
    own = [f.name for f in dataclasses.fields(cls) if f.name != nested]
    inner_cls = hints[nested] if nested else None
    inner = [f.name for f in dataclasses.fields(inner_cls)] if nested else []
    table = {**STUDY_DEFAULTS.get(key, {}), **table}
    for name in table:
        if name not in own and name not in inner:
            raise _unknown(key, name, own + inner, source)
    inner_hints = typing.get_type_hints(inner_cls) if nested else {}
    for name, value in table.items():  # a list of pairs may be written as a table
        typ = hints.get(name, inner_hints.get(name))
        if isinstance(value, dict) and typing.get_origin(typ) is tuple:
            table[name] = [[k, v] for k, v in value.items()]
    try:
        obj = from_mapping(cls, {k: v for k, v in table.items() if k in own}, prefix=key,
                           source=source)
        if nested:
            options = from_mapping(inner_cls, {k: v for k, v in table.items() if k in inner},
                                   prefix=key, source=source)
            obj = dataclasses.replace(obj, **{nested: options})
    except InputError as exc:  # an options object's own checks know neither file nor section
        msg = str(exc)
        if msg.startswith(source):
            raise
        named = msg.split(" ", 1)[0] in own + inner
        raise InputError(f"{source}: {key}.{msg}" if named else f"{source} [{key}]: {msg}") \
            from None
    return obj


def _optional_section(key: str, cls, table: dict, source: str):
    """An optional section from its table (unknown keys, types, ranges: one-line errors)."""
    known = [f.name for f in dataclasses.fields(cls)]
    for name in table:
        if name not in known:
            raise _unknown(key, name, known, source)
    try:
        return from_mapping(cls, table, prefix=key, source=source)
    except InputError as exc:  # the options' own cross-key checks know neither file nor key
        msg = str(exc)
        if msg.startswith(source):
            raise
        named = msg.split(" ", 1)[0] in known
        raise InputError(f"{source}: {key}.{msg}" if named else f"{source}: {msg}") from None


def load_study(path: str | Path) -> Study:
    """Read and check a study file.

    Raises
    ------
    InputError
        Missing file, bad TOML, unknown section or key, wrong type or range,
        a simulator or optimiser table its own loader rejects, a design file
        that does not exist, or an optimiser grid whose wheel radius is not the
        simulated vehicle's.
    """
    p = Path(path)
    data = read_toml(p, "study file", "a study TOML such as studies/quick.toml")
    known = list(_SECTIONS) + list(_RAW) + list(_OPTIONAL)
    kwargs = {}
    for key, value in data.items():
        if key not in known:
            close = difflib.get_close_matches(key, known, n=1)
            hint = f"; did you mean [{close[0]}]?" if close else f" (known: {', '.join(known)})"
            raise InputError(f"{p}: unknown section [{key}]{hint}")
        if not isinstance(value, dict):
            raise InputError(f"{p}: {key} must be a table [{key}], got {value!r}")
        if key in _RAW:
            kwargs[key] = value
    _check_tables(data, p)
    for key in _SECTIONS:
        kwargs[key] = _section(key, dict(data.get(key, {})), str(p))
    for key, cls in _OPTIONAL.items():
        if key in data:
            kwargs[key] = _optional_section(key, cls, dict(data[key]), str(p))
    study = Study(path=p.resolve(), **kwargs)
    # the simulator and optimiser tables are checked by their own loaders now, so that
    # a bad study fails before anything runs
    from surrogate.optimise.config import OptimiseConfig
    from surrogate.sim.config import SimConfig

    for table, build in (("simulator", SimConfig.from_dict),
                         ("optimise", OptimiseConfig.from_dict)):
        try:
            build(getattr(study, table), source=f"{p} [{table}]")
        except InputError as exc:  # checks made in __post_init__ do not know the file
            msg = str(exc)
            raise InputError(msg if msg.startswith(str(p)) else f"{p} [{table}]: {msg}") from None
    for key in ("design", "heldout", "campaign"):
        ref = getattr(study.doe, key)
        if ref and ref not in _named_designs() and not Path(study.resolve(ref)).is_file():
            raise InputError(f"{p}: doe.{key} = {ref!r} is neither a named design "
                             f"({', '.join(sorted(_named_designs()))}) nor an existing file "
                             f"(paths are relative to the study file)")
    wheel_radius_m = _check_whole(study, p)
    return dataclasses.replace(study, optimise=_grid_on_the_vehicle(study.optimise,
                                                                    wheel_radius_m, p))


def _check_tables(data: dict, p: Path) -> None:
    """The rules a section's options object cannot see once built (it drops duplicates)."""
    formats = data.get("export", {}).get("formats")
    if isinstance(formats, list):
        dup = [f for i, f in enumerate(formats) if f in formats[:i]]
        if dup:
            raise InputError(f"{p}: export.formats lists {dup[0]!r} twice; list each once")


def _grid_on_the_vehicle(optimise: dict, wheel_radius_m: float, p: Path) -> dict:
    """The optimiser table with the grid on the simulated vehicle's wheel radius."""
    grid = optimise.get("grid", {})
    given = grid.get("wheel_radius_m")
    if given is not None and float(given) != wheel_radius_m:
        raise InputError(f"{p}: optimise.grid.wheel_radius_m = {given:g} m is not the simulated "
                         f"vehicle's wheel radius {wheel_radius_m:g} m (simulator.vehicle."
                         "wheel_radius_m); drop it: the grid takes the vehicle's")
    return {**optimise, "grid": {**grid, "wheel_radius_m": wheel_radius_m}}


def _check_whole(study: Study, p: Path) -> float:
    """The rules that span keys or need another loader, all checked before any stage;
    the wheel radius of the vehicle the DoE simulates."""
    from surrogate.checks import check_prefix
    from surrogate.doe import load_design
    from surrogate.sim.config import SimConfig

    if not study.study.run_dir.strip():
        raise InputError(f"{p}: study.run_dir must name a directory, got ''; set it, e.g. "
                         "run_dir = \"runs/study\"")
    if not study.export.formats:
        raise InputError(f"{p}: export.formats is empty; list at least one of csv, json, c, "
                         "dcm")
    check_prefix(study.export.prefix, f"{p}: export.prefix")
    if not study.report.trial_cav_ns_mm:
        raise InputError(f"{p}: report.trial_cav_ns_mm is empty; list at least one c_AV in "
                         "Ns/mm, e.g. [0.4, 6.4]")
    config = SimConfig.from_dict(study.simulator) if study.simulator else None
    vehicle = None
    for key in ("design", "heldout"):
        ref = getattr(study.doe, key)
        if not ref:
            continue
        try:  # the whole design (and its points and simulator config), not only its name
            design = load_design(study.resolve(ref), config=config)
        except InputError as exc:
            raise InputError(f"{p}: doe.{key}: {exc}") from None
        vehicle = vehicle or design.config.vehicle
    return (vehicle or (config or SimConfig()).vehicle).wheel_radius_m
