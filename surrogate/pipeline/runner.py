"""The pipeline: doe -> fit -> optimise -> export -> verify -> report.

Each stage is one call of a stage function of :mod:`surrogate.stages` with the
study's section of that stage as its options; the objects a stage returns (the ``FitSet``,
the ``CrossingTable``) are handed to the stages after it, and a stage whose
inputs come from a skipped stage reads them from the run directory.

A stage's *input key* hashes its options, the contents of its input files
and the package version. A stage whose key and outputs match the manifest of
the previous run is skipped, so a rerun with nothing changed does nothing, a
change of the optimiser weights reruns optimise and what follows, and a
change of the vehicle reruns everything from the DoE. The manifest names
files relative to the run directory, and the key names no path at all, so a
run directory that is moved or copied (with or without its checkout) keeps
every stage up to date.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import logging
import time
from dataclasses import dataclass
from pathlib import Path

from surrogate import __version__
from surrogate._atomic import is_temporary, write_text
from surrogate.errors import InputError
from surrogate.pipeline import _rundir
from surrogate.pipeline._activity import activity
from surrogate.pipeline._rundir import MANIFEST_NAME
from surrogate.pipeline._stages import (
    STAGE_NAMES,
    STAGES,
    Context,
    Stage,
    _relative,
    sha256_file,
)
from surrogate.pipeline.study import Study

__all__ = ["Stage", "STAGES", "STAGE_NAMES", "run_pipeline", "PipelineResult", "sha256_file"]

log = logging.getLogger(__name__)


def _content_key(paths, run_dir) -> dict:
    """Hashes of files, or of every file in a directory, named relative to the run
    directory (``None``: missing)."""
    out = {}
    for p in paths:
        p = Path(p)
        if p.is_dir():
            for f in sorted(p.rglob("*")):
                if f.is_file() and f.suffix != ".sqlite" and not f.name.endswith(
                        (".sqlite-wal", ".sqlite-shm")) and not is_temporary(f):
                    out[_relative(f, run_dir)] = sha256_file(f)
        elif p.is_file():
            out[_relative(p, run_dir)] = sha256_file(p)
        else:
            out[_relative(p, run_dir)] = None
    return out


def _stage_key(stage: Stage, ctx: Context) -> str:
    inputs = {name: sha256_file(p) if Path(p).is_file() else None
              for name, p in stage.inputs(ctx).items()}
    blob = json.dumps({"stage": stage.name, "options": stage.options(ctx), "inputs": inputs,
                       "version": __version__}, sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()


@dataclass
class StageRecord:
    name: str
    action: str  # "ran", "skipped", "disabled"
    seconds: float = 0.0


@dataclass
class PipelineResult:
    run_dir: Path
    stages: list[StageRecord]

    @property
    def ran(self) -> list[str]:
        return [s.name for s in self.stages if s.action == "ran"]

    def summary(self) -> list[str]:
        """The end-of-run lines: the verdict, the table's cells, the exports, the report
        (:func:`surrogate.pipeline.summary.run_summary`)."""
        from surrogate.pipeline.summary import run_summary

        return run_summary(self.run_dir)


def _check_before_writing(ctx: Context, only: str | None) -> None:
    """Runtime options and, for --only, the stage's inputs: checked before any file exists."""
    from surrogate.doe.backends import check_jobs, check_scheduler

    check_jobs(ctx.jobs, ctx.scheduler or None)
    check_scheduler(ctx.scheduler)
    if only is not None:
        stage = STAGES[STAGE_NAMES.index(only)]
        config = ctx.path("config")
        missing = [p for p in stage.inputs(ctx).values()
                   if Path(p).parent != config and not Path(p).exists()]
        if missing:
            raise InputError(f"stage {only} needs {missing[0]}, which does not exist; run the "
                             "earlier stages first (without --only)")


def run_pipeline(study: Study, *, jobs: int | None = None, scheduler: str | None = None,
                 force: bool = False, only: str | None = None,
                 quiet: bool = False) -> PipelineResult:
    """Run the stages of ``study`` that are out of date.

    A run holds the run directory's lock (``run.lock``) while it runs; a second
    run on the same directory is refused. Before a stage reruns, the files it
    wrote last time are removed, and the manifest lists exactly the files it
    writes now; a stage one of whose files is missing or changed reruns.

    Parameters
    ----------
    study : Study
    jobs, scheduler : optional
        Where the DoE trials run (they do not change the results); when both
        are omitted, the study's ``[doe]`` ``jobs`` and ``scheduler``.
    force : bool
        Rerun the stages even when they are up to date, and write into a run
        directory that holds files the runner did not write.
    only : str, optional
        Run this stage alone (its inputs must exist).

    Raises
    ------
    InputError
        Bad runtime options; a run directory that holds files the runner did not
        write (without ``force``), whose manifest is not a file, or that another
        run is using.
    """
    if only is not None and only not in STAGE_NAMES:
        raise InputError(f"--only must be one of {', '.join(STAGE_NAMES)}, got {only!r}")
    if jobs is None and scheduler is None:
        jobs, scheduler = study.doe.options.jobs, study.doe.options.scheduler
    ctx = Context(study=study, run_dir=study.run_dir, jobs=jobs, scheduler=scheduler,
                  quiet=quiet)
    manifest_path = ctx.path(MANIFEST_NAME)
    areas = {st.name: st.areas for st in STAGES}
    _rundir.check_run_dir(ctx.run_dir, _rundir.read_manifest(manifest_path, quiet=True), areas,
                          force=force)
    ctx.manifest = _rundir.read_manifest(manifest_path) or {"stages": {}}
    _check_before_writing(ctx, only)
    try:
        ctx.run_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"cannot create run_dir {str(ctx.run_dir)!r} ({exc.strerror}); "
                         "choose a writable location") from None
    with _rundir.run_dir_lock(ctx.run_dir):
        # the manifest as the lock found it
        ctx.manifest = _rundir.read_manifest(manifest_path) or {"stages": {}}
        _save_manifest(ctx, manifest_path)  # the directory is the run's from its first file on
        _rundir.write_configs(ctx)
        # the DoE and verify stages start their local worker processes once
        with contextlib.ExitStack() as workers:
            if not scheduler:
                from surrogate.doe import shared_workers

                workers.enter_context(shared_workers())
            records = _run_stages(ctx, manifest_path, only, force)
    return PipelineResult(ctx.run_dir, records)


def _save_manifest(ctx: Context, manifest_path: Path) -> None:
    ctx.manifest["study"] = _relative(ctx.study.path, ctx.run_dir)
    ctx.manifest["version"] = __version__
    write_text(manifest_path, json.dumps(ctx.manifest, indent=2, sort_keys=True))


def _up_to_date(stage: Stage, ctx: Context, key: str) -> bool:
    """The stage's key is the manifest's, and every file it listed is there unchanged."""
    prev = ctx.manifest["stages"].get(stage.name, {})
    listed = _rundir.listed_files(prev)
    if listed is None or prev.get("input_key") != key:
        return False
    now = _content_key([ctx.path(*rel.split("/")) for rel in listed], ctx.run_dir)
    return (prev.get("outputs") == now and all(v is not None for v in now.values())
            and all(Path(p).exists() for p in stage.outputs(ctx)))


def _clear(stage: Stage, ctx: Context, manifest_path: Path, entry: dict | None) -> None:
    """Remove the files the stage listed last time and record it as running (or, given
    ``entry=None``, as absent)."""
    listed = _rundir.listed_files(ctx.manifest["stages"].get(stage.name)) or []
    removed = _rundir.remove_listed(ctx.run_dir, stage.areas, listed)
    if removed:
        log.info("stage %s: removed its %d earlier files", stage.name, len(removed))
    if entry is None:
        ctx.manifest["stages"].pop(stage.name, None)
    else:
        ctx.manifest["stages"][stage.name] = entry
    _save_manifest(ctx, manifest_path)


def _run_stages(ctx, manifest_path, only, force) -> list[StageRecord]:
    """Run the stages that are out of date, updating the manifest; their records."""
    records = []
    for stage in STAGES:
        if only is not None and stage.name != only:
            continue
        if not stage.enabled(ctx):
            if stage.name in ctx.manifest["stages"]:  # its earlier files are no output now
                _clear(stage, ctx, manifest_path, None)
            records.append(StageRecord(stage.name, "disabled"))
            continue
        missing = [p for p in stage.inputs(ctx).values() if not Path(p).exists()]
        if missing:
            raise InputError(f"stage {stage.name} needs {missing[0]}, which does not exist; "
                             "run the earlier stages first (without --only)")
        key = _stage_key(stage, ctx)
        if not force and _up_to_date(stage, ctx, key):
            records.append(StageRecord(stage.name, "skipped"))
            continue
        _clear(stage, ctx, manifest_path, {"running": True})
        for out in stage.outputs(ctx):
            Path(out).parent.mkdir(parents=True, exist_ok=True)
        before = _rundir.snapshot(ctx.run_dir, stage.areas)
        log.info("stage %s: running", stage.name)
        t0 = time.perf_counter()
        with activity(stage.name, enabled=False if ctx.quiet or stage.bars else None):
            ctx.results[stage.name] = stage.run(ctx)
        seconds = time.perf_counter() - t0
        files = _rundir.written_since(ctx.run_dir, stage.areas, before)
        ctx.manifest["stages"][stage.name] = {
            "input_key": key,
            "options": stage.options(ctx),
            "inputs": _content_key(stage.inputs(ctx).values(), ctx.run_dir),
            "files": files,
            "outputs": _content_key([ctx.path(*f.split("/")) for f in files], ctx.run_dir),
            "seconds": round(seconds, 3),
            "finished_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        }
        _save_manifest(ctx, manifest_path)
        records.append(StageRecord(stage.name, "ran", seconds))
    return records
