"""The verification's trials: the anticipatory controller rebuilt from plain data in any process.

A verification trial carries its controller as a plain mapping (its
:class:`~surrogate.control.ControllerSpec`, part of the trial's key in the
store) and the path of its table (not part of the key, so that a moved run
keeps its trials). :func:`controlled_row` is the DoE runner's trial function:
in any worker process it rebuilds the lookup (the Python one, or the compiled
C export with ``lookup = "c"``; both cached per process; a C lookup that
cannot be built or loaded fails the trial with a
:class:`~surrogate.verify.sil.SilBuildError`, and such a trial is run again by
the next verification), simulates the
crossing with :func:`surrogate.sim.stepper.run_trial` and returns the dataset
row, whose ``cav_ns_mm``, ``tau_nm`` and ``torque_policy`` are the commanded
settings. A trial without a controller is an ordinary open-loop trial. The
baseline runs through the same loop with ``lookup = "baseline"``: it commands
the maximum damping (the initial c_AV) and hold-speed at detection, so that a
table whose decision is the baseline's gives the baseline's trajectory bit for
bit.
"""

from __future__ import annotations

import logging
import math
import tempfile
from pathlib import Path

from surrogate.control import BaselineLookup, ControllerSpec, TableController, TableLookup
from surrogate.errors import InputError

__all__ = ["controlled_row", "make_lookup", "make_flight_law", "flight_sha256",
           "TRIAL_FUNCTION", "controller_specs",
           "simulate_in_process", "simulate_with_runner", "build_failures"]

log = logging.getLogger(__name__)

TRIAL_FUNCTION = "surrogate.verify.trials:controlled_row"
"""The runner's ``module:name`` of :func:`controlled_row` (part of every trial's key)."""

_LOOKUPS: dict = {}
_FLIGHT_TABLES: dict = {}


def flight_sha256(table) -> str:
    """The digest of a table's flight law (its ``meta["flight"]``), or ``""`` without one."""
    import hashlib
    import json

    entry = table.meta.get("flight")
    if entry is None:
        return ""
    return hashlib.sha256(json.dumps(entry, sort_keys=True).encode()).hexdigest()


def make_flight_law(table_path, table_sha256: str, kind: str, digest: str):
    """A fresh flight law of the table at ``table_path``: its Python twin or its C.

    Parameters
    ----------
    kind : {"python", "c"}
    digest : str
        :func:`flight_sha256` of the table when the verification started.
    """
    key = (str(table_path), table_sha256)
    if key not in _FLIGHT_TABLES:
        from surrogate.optimise import read_table

        _FLIGHT_TABLES[key] = read_table(table_path)
    table = _FLIGHT_TABLES[key]
    if flight_sha256(table) != digest:
        raise InputError(f"the flight law of table {str(table_path)!r} changed during the "
                         "verification; run it again")
    if kind == "python":
        from surrogate.control.flight_meta import flight_law_of

        return flight_law_of(table)
    if kind != "c":
        raise InputError(f"flight must be 'python' or 'c', got {kind!r}")
    from surrogate.verify.sil import CompilerMissing, SilBuildError, load_flight_law

    try:
        return load_flight_law(table)
    except SilBuildError:
        raise
    except (CompilerMissing, InputError) as exc:  # stored as a build failure: run again
        raise SilBuildError(str(exc)) from None


def make_lookup(table_path, table_sha256: str, lookup: str):
    """The lookup of the table at ``table_path`` (cached per process).

    Parameters
    ----------
    table_path : path
        The table's CSV.
    table_sha256 : str
        Its digest when the verification started (a changed table is an error).
    lookup : {"python", "c"}
        :class:`~surrogate.control.TableLookup`, or the compiled C export.
    """
    key = (str(table_path), table_sha256, lookup)
    if key in _LOOKUPS:
        return _LOOKUPS[key]
    from surrogate.optimise import read_table

    table = read_table(table_path)
    if table.meta["table_sha256_read"] != table_sha256:
        raise InputError(f"table {str(table_path)!r} changed during the verification; "
                         "run it again")
    if lookup == "c":
        from surrogate.verify.sil import CompilerMissing, SilBuildError, load_lookup

        try:
            obj = load_lookup(table)
        except SilBuildError:
            raise
        except (CompilerMissing, InputError) as exc:  # stored as a build failure: run again
            raise SilBuildError(str(exc)) from None
    elif lookup == "python":
        obj = TableLookup(table)
    else:
        raise InputError(f"lookup must be 'python' or 'c', got {lookup!r}")
    _LOOKUPS[key] = obj
    return obj


def controlled_row(trial: dict, config=None) -> dict:
    """Dataset row of a trial: closed loop when it carries a ``controller``.

    Parameters
    ----------
    trial : dict
        ``ho_m``, ``vc_m_s``, ``cav_ns_mm``, ``tau_nm``; ``controller`` (a
        :class:`~surrogate.control.ControllerSpec` as a mapping) and
        ``controller_table`` (the table's CSV) for a closed-loop trial.
    config : SimConfig, optional
        Simulator configuration.
    """
    from surrogate.sim import simulate_row

    spec = trial.get("controller")
    if spec is None:
        return simulate_row(trial, config)
    from surrogate.sim import validate_trial
    from surrogate.sim.config import SimConfig
    from surrogate.sim.metrics import compute_metrics
    from surrogate.sim.stepper import run_trial

    cfg = config or SimConfig()
    if getattr(cfg, "flight", None) is not None and cfg.flight.enabled:
        # the controller brings its own law (or none: the baseline), never the config's
        import dataclasses

        cfg = dataclasses.replace(cfg, flight=dataclasses.replace(cfg.flight, enabled=False))
    spec = ControllerSpec(**spec)
    if spec.lookup == "baseline":
        look = BaselineLookup(spec.initial_cav_ns_mm)
    else:
        look = make_lookup(trial["controller_table"], spec.table_sha256, spec.lookup)
    law = (make_flight_law(trial["controller_table"], spec.table_sha256, spec.flight,
                           spec.flight_sha256) if spec.flight else None)
    t = validate_trial(trial["ho_m"], trial["vc_m_s"], spec.initial_cav_ns_mm, None, cfg)
    traj = run_trial(t, cfg, controller=TableController(
        spec, look, cfg.drive, t.vc_m_s, wheel_radius_m=cfg.vehicle.wheel_radius_m,
        flight_law=law))
    row = compute_metrics(traj)
    ev = traj.events
    if "cav_command_ns_mm" in ev:
        tau = ev["tau_command_nm"]
        row.update(cav_ns_mm=ev["cav_command_ns_mm"],
                   tau_nm=math.nan if tau is None else tau,
                   torque_policy="hold-speed" if tau is None else "constant")
    elif row["status"] == "ok":
        row.update(status="failed", message="the obstacle was never detected")
    return row


def controller_specs(table_sha256: str, lookup: str, cav0_ns_mm: float, loop, z,
                     flight: str = "", flight_digest: str = "") -> list[dict]:
    """The controller mappings of the points whose noise draws are ``z`` (n, 2), at ``loop``
    (``flight``, ``flight_digest``: the flight law, see
    :class:`~surrogate.control.ControllerSpec`)."""
    return [ControllerSpec(table_sha256=table_sha256, lookup=lookup, flight=flight,
                           flight_sha256=flight_digest,
                           detection_distance_m=float(loop.detection_distance_m),
                           damper_time_constant_s=float(loop.damper_time_constant_s),
                           initial_cav_ns_mm=float(cav0_ns_mm), sigma_ho_m=float(loop.sigma_ho_m),
                           sigma_vc_m_s=float(loop.sigma_vc_m_s), z_ho=float(zh),
                           z_vc=float(zv)).to_dict() for zh, zv in z]


def simulate_in_process(simulate, trials, table, config) -> list[dict]:
    """Rows of ``trials`` from a stand-in ``simulate(trial, config)``, decided here from
    the true speed, without the runner."""
    look = TableLookup(table)
    rows = []
    for t in trials:
        spec = t.get("controller")
        if spec is None or spec["lookup"] == "baseline":
            row = dict(simulate({k: t[k] for k in ("ho_m", "vc_m_s", "cav_ns_mm", "tau_nm")},
                                config))
            row.setdefault("cav_ns_mm", t["cav_ns_mm"])
            row.setdefault("tau_nm", math.nan)
            rows.append(row)
            continue
        ctrl = TableController(ControllerSpec(**spec), look, config.drive, t["vc_m_s"])
        cav, tau = ctrl.decide(t["vc_m_s"], t["ho_m"])
        row = dict(simulate({"ho_m": t["ho_m"], "vc_m_s": t["vc_m_s"], "cav_ns_mm": cav,
                             "tau_nm": tau}, config))
        row.update(cav_ns_mm=cav, tau_nm=math.nan if tau is None else tau,
                   torque_policy="hold-speed" if tau is None else "constant")
        rows.append(row)
    return rows


def simulate_with_runner(trials, config, work, table_path, jobs, scheduler, store,
                         progress, retry_failed: bool = False) -> list[dict]:
    """Rows of ``trials`` simulated by the DoE runner with :func:`controlled_row`.

    Stored failed trials are run again with ``retry_failed``; those that failed
    because their C lookup could not be built or loaded (:data:`BUILD_FAILURE`)
    always are.
    """
    from surrogate.doe import read_dataset
    from surrogate.doe.runner import run_campaign, store_path
    from surrogate.verify.design import ControlledDesign

    for t in trials:
        if t.get("controller") is not None and (t["controller"]["lookup"] != "baseline"
                                                or t["controller"].get("flight")):
            t["controller_table"] = str(table_path)
    design = ControlledDesign.from_trials(trials, config)
    out = Path(work) / "verify_trials.csv"
    store = Path(store) if store is not None else store_path(out)
    run = dict(jobs=jobs, scheduler=scheduler, store=store, trial_function=TRIAL_FUNCTION,
               progress=progress, command="surrogate verify")
    again = [] if retry_failed else build_failures(design, store)
    if again:
        Path(work).mkdir(parents=True, exist_ok=True)
        log.warning("%d stored verification trials failed because the C lookup could not be "
                    "built or loaded; running them again", len(again))
        with tempfile.TemporaryDirectory(prefix=".retry-", dir=work) as tmp:
            run_campaign(ControlledDesign.from_trials(again, config), Path(tmp) / "retry.csv",
                         retry_failed=True, **run)
    res = run_campaign(design, out, retry_failed=retry_failed, **run)
    log.info("%s", res.summary())
    df = read_dataset(res.out)
    return df.to_dict("records")


def build_failures(design, store) -> list[dict]:
    """The trials of ``design`` stored as failed because their C lookup could not be built
    or loaded."""
    from surrogate import __version__
    from surrogate.doe.keys import trial_keys
    from surrogate.doe.store import TrialStore
    from surrogate.verify.sil import BUILD_FAILURE

    if not Path(store).is_file():
        return []
    trials = design.trials()
    keys = trial_keys(trials, design.config, __version__, TRIAL_FUNCTION)
    with TrialStore(store) as db:
        failed = {k for k, row in db.rows(keys).items() if row.get("status") == "failed"
                  and str(row.get("message", "")).startswith(BUILD_FAILURE)}
    return [t for k, t in zip(keys, trials, strict=True) if k in failed]
