"""What a run directory holds: its lock, its own files, and each stage's outputs.

A run directory holds the manifest, the resolved configs, the lock, and one
*area* per stage (``doe/``, ``fit/``, ..., the report's ``report/`` and
``report.html``). Every file a stage writes is listed under that stage in the
manifest; a stage's trial stores and work folders (``*.sqlite``, ``*_trials/``)
are its *caches*: kept across reruns, never listed. Before a stage reruns, the
files it listed last time are removed, so what it no longer writes does not stay
behind; a file that is neither the run's own, a cache, nor listed is *foreign*,
and a run directory holding one is refused unless the run is forced.

The lock is ``run.lock`` in the run directory, held with :func:`fcntl.flock`
for the whole run and holding the holder's pid. The system releases it when the
holder exits, however it exits, so the lock of a dead process is taken over by
the next run; a second run while the first is alive is refused at once.
"""

from __future__ import annotations

import contextlib
import json
import logging
import os
from collections.abc import Iterable
from pathlib import Path

from surrogate._atomic import is_temporary, write_text
from surrogate._typedconfig import tomlable
from surrogate.errors import InputError

__all__ = ["LOCK_NAME", "MANIFEST_NAME", "run_dir_lock", "check_run_dir", "is_cache",
           "area_files", "listed_files", "snapshot", "written_since", "remove_listed",
           "read_manifest", "write_configs"]

log = logging.getLogger(__name__)

LOCK_NAME = "run.lock"
MANIFEST_NAME = "manifest.json"
#: Top-level names the runner itself writes, beside the stages' areas.
OWN_NAMES = (MANIFEST_NAME, LOCK_NAME, "config")


def is_cache(rel: str) -> bool:
    """True for a file of a stage's caches (``rel``: relative to the run directory).

    Examples
    --------
    >>> [is_cache(p) for p in ("doe/dataset.sqlite", "verify/verify_trials/x.csv",
    ...                        "doe/dataset.csv")]
    [True, True, False]
    """
    parts = rel.split("/")
    name = parts[-1]
    return (name.endswith((".sqlite", ".sqlite-wal", ".sqlite-shm")) or is_temporary(name)
            or any(p.endswith("_trials") for p in parts[:-1]))


def _relative(path: Path, run_dir: Path) -> str:
    return Path(os.path.relpath(path, run_dir)).as_posix()


def area_files(run_dir: Path, area: Iterable[str]) -> list[str]:
    """The files of an area (names relative to the run directory), caches left out."""
    out = []
    for name in area:
        p = run_dir / name
        if p.is_file():
            out.append(name)
        elif p.is_dir():
            out += [_relative(f, run_dir) for f in sorted(p.rglob("*")) if f.is_file()]
    return [r for r in out if not is_cache(r)]


def snapshot(run_dir: Path, area: Iterable[str]) -> dict[str, tuple]:
    """Identity (inode, size, mtime) of each file of an area, to see what a stage wrote."""
    out = {}
    for rel in area_files(run_dir, area):
        st = (run_dir / rel).stat()
        out[rel] = (st.st_ino, st.st_size, st.st_mtime_ns)
    return out


def written_since(run_dir: Path, area: Iterable[str], before: dict[str, tuple]) -> list[str]:
    """The files of an area written (created or replaced) since ``before`` was taken."""
    now = snapshot(run_dir, area)
    return sorted(rel for rel, ident in now.items() if before.get(rel) != ident)


def _inside(run_dir: Path, rel: str) -> Path | None:
    """``rel`` as a path inside the run directory, or None if it points outside."""
    if not isinstance(rel, str) or not rel or Path(rel).is_absolute():
        return None
    root = run_dir.resolve()
    p = (run_dir / rel).resolve()
    return p if p != root and root in p.parents else None


def remove_listed(run_dir: Path, area: Iterable[str], listed: Iterable[str]) -> list[str]:
    """Remove the files of ``listed`` that lie in the stage's area (never outside the run
    directory, never a cache), then the folders of the area left empty; those removed."""
    area = tuple(area)
    removed = []
    for rel in listed:
        p = _inside(run_dir, rel)
        if p is None or is_cache(rel) or rel.split("/")[0] not in area or not p.is_file():
            continue
        p.unlink()
        removed.append(rel)
    for name in area:
        top = run_dir / name
        if top.is_dir():
            for d in sorted((d for d in top.rglob("*") if d.is_dir()), reverse=True):
                with contextlib.suppress(OSError):
                    d.rmdir()  # only succeeds when empty
    return removed


def listed_files(entry, earlier: bool = True) -> list[str] | None:
    """The files a stage's manifest entry lists (None: none known, as of a stage never
    recorded or interrupted); ``earlier``: of a manifest written before the entries
    listed their files, the files whose hashes it holds."""
    if not isinstance(entry, dict) or entry.get("running"):
        return None
    files = entry.get("files", entry.get("outputs") if earlier else None)
    if isinstance(files, dict):
        files = list(files)
    if not isinstance(files, list):
        return None
    return sorted({f for f in files if isinstance(f, str)})


def foreign_files(run_dir: Path, manifest: dict | None, areas: dict[str, tuple[str, ...]]):
    """Files of ``run_dir`` that the runner did not write (relative names, sorted)."""
    if not run_dir.is_dir():
        return []
    entries = sorted(p.name for p in run_dir.iterdir())
    if manifest is None:
        return entries
    stages = manifest.get("stages", {}) if isinstance(manifest, dict) else {}
    stages = stages if isinstance(stages, dict) else {}
    owner = {top: stage for stage, area in areas.items() for top in area}
    foreign = []
    for name in entries:
        if name in OWN_NAMES or is_temporary(name):
            continue
        if name not in owner:
            foreign.append(name)
            continue
        listed = listed_files(stages.get(owner[name]), earlier=False)
        if listed is None:  # a stage never recorded, or interrupted: its area is its own
            continue
        foreign += [r for r in area_files(run_dir, (name,)) if r not in listed]
    return sorted(foreign)


def check_run_dir(run_dir: Path, manifest: dict | None, areas: dict[str, tuple[str, ...]],
                  force: bool = False) -> None:
    """Refuse a run directory that is a file, whose manifest is not a file, or (unless
    ``force``) that holds files the runner did not write.

    ``manifest`` is the directory's manifest (None when there is none), ``areas`` the
    top-level names each stage writes.
    """
    if run_dir.exists() and not run_dir.is_dir():
        raise InputError(f"run_dir {str(run_dir)!r} is a file; set study.run_dir to a "
                         "directory")
    mpath = run_dir / MANIFEST_NAME
    if mpath.exists() and not mpath.is_file():
        raise InputError(f"the manifest {str(mpath)!r} is not a file; remove it or choose "
                         "another run_dir")
    foreign = [] if force else foreign_files(run_dir, manifest, areas)
    if foreign:
        more = f" and {len(foreign) - 1} more" if len(foreign) > 1 else ""
        raise InputError(f"run_dir {str(run_dir)!r} holds files surrogate run did not write "
                         f"({str(run_dir / foreign[0])!r}{more}); choose a new or empty "
                         "run_dir, or pass --force to write into it anyway")


@contextlib.contextmanager
def run_dir_lock(run_dir: Path):
    """Hold the run directory's lock for the ``with`` block; refuse if another process
    holds it."""
    import fcntl

    path = run_dir / LOCK_NAME
    try:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
    except OSError as exc:
        raise InputError(f"cannot create the lock {str(path)!r} ({exc.strerror}); choose a "
                         "writable run_dir") from None
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(fd, 64, 0).decode(errors="replace").strip() or "unknown"
            raise InputError(f"run_dir {str(run_dir)!r} is in use by another surrogate run "
                             f"(pid {holder}, lock {str(path)!r}); wait for it to finish or "
                             "choose another run_dir") from None
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        yield path
    finally:
        os.close(fd)  # releases the lock


def read_manifest(path: Path, quiet: bool = False) -> dict | None:
    """The manifest at ``path`` (None: there is none; every stage reruns if it is broken)."""
    if not path.is_file():
        return None
    try:
        manifest = json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError, OSError):
        if not quiet:
            log.warning("manifest %s is unreadable; every stage reruns", path)
        return {"stages": {}}
    if not (isinstance(manifest, dict) and isinstance(manifest.get("stages"), dict)
            and all(isinstance(v, dict) for v in manifest["stages"].values())):
        if not quiet:
            log.warning("manifest %s is not a manifest; every stage reruns", path)
        return {"stages": {}}
    return manifest


def write_configs(ctx) -> None:
    """The resolved configs of the study, written beside the results."""
    import tomli_w

    from surrogate.doe import load_design
    from surrogate.sim.config import SimConfig

    s = ctx.study
    cfg_dir = ctx.path("config")
    cfg_dir.mkdir(parents=True, exist_ok=True)
    # the vehicle the DoE simulates: the study's [simulator], or the design's own config
    study_sim = SimConfig.from_dict(s.simulator) if s.simulator else None
    sim = load_design(s.resolve(s.doe.design), config=study_sim).config.to_dict()
    opt = s.optimise_config.to_dict()
    resolved = s.tables()
    resolved["simulator"] = sim
    resolved["optimise"] = opt
    for name, data in (("simulator.toml", sim), ("optimise.toml", opt),
                       ("study.toml", resolved)):
        text = tomli_w.dumps(tomlable(data))
        target = cfg_dir / name
        if not target.is_file() or target.read_text() != text:  # keep mtimes of unchanged files
            write_text(target, text)
