"""The pipeline's stages: what each one runs, what defines its result, what it reads and writes.

:data:`STAGES` lists them in order; :mod:`surrogate.pipeline.runner` runs them.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from surrogate.pipeline import _rundir
from surrogate.pipeline.study import Study

__all__ = ["Stage", "Context", "STAGES", "STAGE_NAMES", "sha256_file"]

log = logging.getLogger(__name__)


def sha256_file(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


@dataclass
class Context:
    """What a stage needs: the study, the run directory, the runtime options and the
    objects the stages before it returned in this run."""

    study: Study
    run_dir: Path
    jobs: int | None = None
    scheduler: str | None = None
    quiet: bool = False
    results: dict = field(default_factory=dict)
    manifest: dict = field(default_factory=lambda: {"stages": {}})

    def path(self, *parts: str) -> Path:
        return self.run_dir.joinpath(*parts)

    def result(self, stage: str, *parts: str):
        """The object ``stage`` returned in this run, else its file in the run directory."""
        return self.results.get(stage, self.path(*parts))


@dataclass(frozen=True)
class Stage:
    """A pipeline stage: what it runs, what defines its result, what it reads and writes.

    ``run(ctx)`` calls the stage function and returns its object;
    ``options(ctx)`` the JSON-able settings that define the result (no paths,
    no runtime options such as the number of workers); ``inputs(ctx)`` maps a
    name of each input file (for the key: a path in the run directory or a
    study key such as ``doe.design``) to its path; ``outputs(ctx)`` the files
    (or directories) it must leave behind. ``area`` names the top-level files and
    folders of the run directory the stage writes into (default: its name);
    every file it writes there is listed in the manifest. ``bars``: the stage shows
    its own progress bars (its trials); the runner shows the others' elapsed time.
    """

    name: str
    run: Callable
    options: Callable
    inputs: Callable
    outputs: Callable
    enabled: Callable = field(default=lambda ctx: True)
    area: tuple[str, ...] = ()
    bars: bool = False

    @property
    def areas(self) -> tuple[str, ...]:
        """The top-level names of the run directory the stage writes."""
        return self.area or (self.name,)


def _sim_config_file(ctx) -> Path | None:
    """The study's [simulator] table with the flight stage's law, or the study's
    [simulator] table (a design file may carry its own instead)."""
    if _flight_on(ctx):
        return ctx.path("flight", "simulator.toml")
    return ctx.path("config", "simulator.toml") if ctx.study.simulator else None


def _flight_on(ctx) -> bool:
    """Whether the study runs the flight law (a study without a [flight] table does not)."""
    flight = getattr(ctx.study, "flight", None)
    return bool(flight is not None and flight.enabled)


def _verify_sim_config(ctx) -> Path:
    """The vehicle the closed-loop check simulates."""
    return ctx.path("flight" if _flight_on(ctx) else "config", "simulator.toml")


def _flight_run(ctx):
    from surrogate.sim.config import load_sim_config
    from surrogate.stages.flight import choose_flight_law

    return choose_flight_law(load_sim_config(ctx.path("config", "simulator.toml")),
                             ctx.study.flight, ctx.path("flight"),
                             jobs=None if ctx.scheduler else ctx.jobs, scheduler=ctx.scheduler,
                             progress=False if ctx.quiet else None)


def _flight_meta(ctx) -> dict | None:
    """The table's flight law: the chosen parameters and the drive's motor line."""
    if not _flight_on(ctx):
        return None
    from surrogate.sim.config import load_sim_config

    result = ctx.result("flight", "flight", "flight.json")
    if not isinstance(result, dict):
        result = json.loads(Path(result).read_text())
    from surrogate.control.flight import FlightLawParams
    from surrogate.control.flight_meta import flight_meta

    drive = load_sim_config(ctx.path("flight", "simulator.toml")).drive
    return flight_meta(FlightLawParams.from_dict(result["params"]), drive.stall_torque_nm,
                       drive.no_load_speed_rad_s, drive.motor_torque_limit_nm,
                       drive.brake_torque_limit_nm)


def _doe_options(ctx):
    """The study's DoE options, run where the runtime options say."""
    from surrogate._typedconfig import replace

    opts = ctx.study.doe.options
    return replace(opts, jobs=None if ctx.scheduler else ctx.jobs, scheduler=ctx.scheduler,
                   progress=False if ctx.quiet else opts.progress)


def _doe_run(ctx):
    from surrogate.stages import doe_command, run_doe

    s = ctx.study
    options = _doe_options(ctx)
    config = _sim_config_file(ctx)
    runs = [("dataset", s.doe.design)] + ([("heldout", s.doe.heldout)] if s.doe.heldout else [])
    runs += [("campaign", s.doe.campaign)] if s.doe.campaign else []
    results = []
    for name, ref in runs:
        design, out = s.resolve(ref), ctx.path("doe", f"{name}.csv")
        results.append(run_doe(design, out, options, config=config,
                               command=doe_command(design, out, options, config=config)))
    return results


def _doe_key_options(ctx):
    """A named design counts by its name, a design file by its content (an input); the
    options that change the dataset count when they are not their defaults."""
    from surrogate.stages import DoeOptions

    s = ctx.study

    def design(ref):
        return ref if not ref or ref in _named_designs() else "file"

    opts, default = s.doe.options, DoeOptions()
    return {"design": design(s.doe.design), "heldout": design(s.doe.heldout),
            **({"campaign": design(s.doe.campaign)} if s.doe.campaign else {}),
            **{k: getattr(opts, k) for k in ("trial_function", "retry_failed")
               if getattr(opts, k) != getattr(default, k)},
            "simulator": bool(s.simulator)}


def _named_designs():
    from surrogate.doe import NAMED_DESIGNS

    return NAMED_DESIGNS


def _doe_inputs(ctx):
    from surrogate.doe import design_files

    s = ctx.study
    files = {"config/simulator.toml": ctx.path("config", "simulator.toml")}
    if _flight_on(ctx):
        files["flight/simulator.toml"] = ctx.path("flight", "simulator.toml")
    for key in ("design", "heldout", "campaign"):
        ref = getattr(s.doe, key)
        if ref and ref not in _named_designs() and Path(s.resolve(ref)).is_file():
            # the design file and what it reads: its points CSV, its simulator config
            for i, f in enumerate(design_files(s.resolve(ref))):
                files[f"doe.{key}" + (f".{i}" if i else "")] = f
    return files


def _doe_outputs(ctx):
    out = [ctx.path("doe", "dataset.csv")]
    if ctx.study.doe.heldout:
        out.append(ctx.path("doe", "heldout.csv"))
    if ctx.study.doe.campaign:
        out.append(ctx.path("doe", "campaign.csv"))
    return out


def _fit_data(ctx):
    """The fitted trials: the design's, and the torque campaign's when there is one."""
    data = ctx.path("doe", "dataset.csv")
    if not ctx.study.doe.campaign:
        return data
    import pandas as pd

    from surrogate.doe import read_dataset

    return pd.concat([read_dataset(data), read_dataset(ctx.path("doe", "campaign.csv"))],
                     ignore_index=True)


def _fit_run(ctx):
    from surrogate.stages import fit_dataset

    heldout = ctx.path("doe", "heldout.csv") if ctx.study.doe.heldout else None
    return fit_dataset(_fit_data(ctx), ctx.study.fit,
                       out=ctx.path("fit", "fits.json"), figures=ctx.path("fit", "figures"),
                       heldout=heldout, validation_out=ctx.path("fit", "validation.csv"))


def _fit_outputs(ctx):
    out = [ctx.path("fit", "fits.json")]
    if ctx.study.doe.heldout:
        out.append(ctx.path("fit", "validation.csv"))
    return out


def _optimise_run(ctx):
    from surrogate.optimise import load_optimise_config
    from surrogate.stages import optimise_fits

    return optimise_fits(ctx.result("fit", "fit", "fits.json"),
                         load_optimise_config(ctx.path("config", "optimise.toml")),
                         out=ctx.path("optimise", "table.csv"),
                         figures=ctx.path("optimise", "figures"), flight=_flight_meta(ctx))


def _export_run(ctx):
    from surrogate.stages import write_exports

    opts = ctx.study.export
    fits = ctx.result("fit", "fit", "fits.json") if "mat" in opts.formats else None
    return write_exports(ctx.result("optimise", "optimise", "table.csv"), ctx.path("export"),
                         opts, fits=fits)


def _verify_options(ctx):
    return ctx.study.verify


def _verify_key_options(ctx):
    """The verify options and, with software in the loop, whether a C compiler is found:
    the lookup it verifies, so that the stage reruns when a compiler appears or goes."""
    opts = _verify_options(ctx)
    key = opts.to_dict()
    if opts.sil:
        from surrogate.verify.sil_cache import find_compiler

        key["sil_compiler_found"] = find_compiler() is not None
    return key


def _verify_run(ctx):
    from surrogate.stages import verify_closed_loop

    report = verify_closed_loop(ctx.result("optimise", "optimise", "table.csv"),
                                _verify_options(ctx),
                                fits=ctx.result("fit", "fit", "fits.json"),
                                sim_config=_verify_sim_config(ctx),
                                out=ctx.path("verify", "verify.csv"),
                                jobs=None if ctx.scheduler else ctx.jobs,
                                scheduler=ctx.scheduler,
                                progress=False if ctx.quiet else None)
    for note in report.notes:
        log.warning("verify: %s", note)
    _calibrated_fits(ctx, report)
    return report


def _calibrated_fits(ctx, report) -> None:
    """With decision models: their conformal intervals calibrated on this closed loop,
    written as ``verify/fits.calibrated.json`` (the fits of later checks and rounds)."""
    if not getattr(getattr(ctx.study, "fit", None), "decision", False):
        return
    from surrogate.optimise import load_fits
    from surrogate.verify.calibration import calibrate_fits

    fits = load_fits(ctx.path("fit", "fits.json"))  # a copy: the fit stage's stays as fitted
    calibrate_fits(fits, [report.points])
    fits.to_json(ctx.path("verify", "fits.calibrated.json"))


def _verify_outputs(ctx):
    out = [ctx.path("verify", "verify.csv")]
    if getattr(getattr(ctx.study, "fit", None), "decision", False):
        out.append(ctx.path("verify", "fits.calibrated.json"))
    return out


def _refine_on(ctx) -> bool:
    """Whether the study refines (a [refine] table with a budget, and a verification)."""
    refine = getattr(ctx.study, "refine", None)
    return bool(refine is not None and refine.enabled and ctx.study.verify.points > 0)


def _refine_run(ctx):
    import pandas as pd

    from surrogate.optimise import load_fits, load_optimise_config
    from surrogate.sim.config import load_sim_config
    from surrogate.stages.refine import RefineInputs, refine_rounds, search_box

    data = _fit_data(ctx)
    if not isinstance(data, pd.DataFrame):
        from surrogate.doe import read_dataset

        data = read_dataset(data)
    fits = ctx.result("fit", "fit", "fits.json")
    fits = load_fits(fits) if isinstance(fits, (str, Path)) else fits
    box = {k: v for k, v in fits.design_box.items() if k in ("vc_m_s", "cav_ns_mm", "tau_nm")}
    if "tau_nm" in box:  # the fits' tau axis is the mean applied torque, braking included;
        # a constant-torque trial commands a drive torque (as the campaign and the optimiser)
        box["tau_nm"] = (max(0.0, box["tau_nm"][0]), box["tau_nm"][1])
    sim = _sim_config_file(ctx)
    inputs = RefineInputs(
        data=data, fits=fits, table=ctx.result("optimise", "optimise", "table.csv"),
        verify_csv=ctx.path("verify", "verify.csv"), fit_options=ctx.study.fit,
        optimise_config=load_optimise_config(ctx.path("config", "optimise.toml")),
        verify_options=_verify_options(ctx), doe_options=_doe_options(ctx),
        design_config=load_sim_config(sim) if sim else None,
        verify_sim_config=_verify_sim_config(ctx), flight=_flight_meta(ctx),
        box=search_box(box, fits.has_torque_factor),
        wheel_radius_m=float(ctx.study.optimise["grid"]["wheel_radius_m"]),
        jobs=None if ctx.scheduler else ctx.jobs, scheduler=ctx.scheduler,
        progress=False if ctx.quiet else None)
    return refine_rounds(inputs, ctx.study.refine, ctx.path("refine"))


def _refine_inputs(ctx):
    return _files(ctx, "doe/dataset.csv",
                  *(["doe/campaign.csv"] if ctx.study.doe.campaign else []),
                  "fit/fits.json", "optimise/table.csv", "verify/verify.csv",
                  "verify/verify.summary.json", "config/optimise.toml", "config/simulator.toml",
                  *(["flight/flight.json", "flight/simulator.toml"] if _flight_on(ctx) else []))


def _refine_options(ctx):
    """The rounds' options and those of the stages each round reruns."""
    return {"refine": ctx.study.refine.to_dict(), "fit": ctx.study.fit.to_dict(),
            "verify": _verify_key_options(ctx), "doe": _doe_key_options(ctx)}


def _report_run(ctx):
    from surrogate.stages import write_report

    return write_report(ctx.study, ctx.run_dir)


def _files(ctx, *names):
    return {n: ctx.path(*n.split("/")) for n in names}


def _report_inputs(ctx):
    """Every file the stages before the report wrote (as the manifest lists them), and the
    files they must leave behind."""
    files = {}
    for st in STAGES:
        if st.name == "report" or not st.enabled(ctx):
            continue
        files.update({_relative(p, ctx.run_dir): p for p in st.outputs(ctx)})
        entry = ctx.manifest["stages"].get(st.name, {})
        files.update({rel: ctx.path(*rel.split("/")) for rel in _rundir.listed_files(entry) or ()})
    files.update(_files(ctx, "config/study.toml"))
    return files


def _relative(path, run_dir) -> str:
    """``path`` relative to the run directory, with forward slashes."""
    return Path(os.path.relpath(path, run_dir)).as_posix()


STAGES = (
    Stage("flight", _flight_run, lambda c: c.study.flight.to_dict(),
          lambda c: _files(c, "config/simulator.toml"),
          lambda c: [c.path("flight", "flight.json"), c.path("flight", "simulator.toml")],
          enabled=_flight_on, bars=True),
    Stage("doe", _doe_run, _doe_key_options, _doe_inputs, _doe_outputs, bars=True),
    Stage("fit", _fit_run, lambda c: c.study.fit.to_dict(),
          lambda c: _files(c, "doe/dataset.csv",
                           *(["doe/heldout.csv"] if c.study.doe.heldout else []),
                           *(["doe/campaign.csv"] if c.study.doe.campaign else [])),
          _fit_outputs),
    Stage("optimise", _optimise_run, lambda c: {},
          lambda c: _files(c, "fit/fits.json", "config/optimise.toml",
                           *(["flight/flight.json", "flight/simulator.toml"]
                             if _flight_on(c) else [])),
          lambda c: [c.path("optimise", "table.csv")]),
    Stage("export", _export_run, lambda c: c.study.export.to_dict(),
          lambda c: _files(c, "optimise/table.csv",
                           *(("fit/fits.json",) if "mat" in c.study.export.formats else ())),
          lambda c: [c.path("export")]),
    Stage("verify", _verify_run, _verify_key_options,
          lambda c: _files(c, "optimise/table.csv", "fit/fits.json", "config/simulator.toml",
                           *(["flight/simulator.toml"] if _flight_on(c) else [])),
          _verify_outputs, enabled=lambda c: c.study.verify.points > 0, bars=True),
    Stage("refine", _refine_run, _refine_options, _refine_inputs,
          lambda c: [c.path("refine", f) for f in ("rounds.csv", "rounds.json", "refine.png")],
          enabled=_refine_on, bars=True),
    Stage("report", _report_run, lambda c: {}, _report_inputs,
          lambda c: [c.path("report.html")], area=("report", "report.html")),
)
STAGE_NAMES = tuple(s.name for s in STAGES)
