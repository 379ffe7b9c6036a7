"""Closed-loop verification of a table in the simulator: :func:`verify_table`.

:func:`verify_table` draws seeded (vc, hO) points inside the table's range and
off the paper's DoE levels (:func:`~surrogate.verify.verify_points`) and
simulates each twice: in closed loop with the table (the anticipatory strategy
of the paper's section 4, :class:`~surrogate.control.TableController`: c_AV at
its maximum until the obstacle is detected ``detection_distance_m`` ahead, then
the table's c_AV and torque policy looked up from the measured vc and hO, with
seeded Gaussian measurement noise and a first-order damper lag), and with the
paper's baseline (maximum damping, hold-speed torque) through the same loop
(detection, lag: a table that decides the baseline's settings gives the
baseline's trajectory). The lookup is the Python one
(:class:`~surrogate.control.TableLookup`), or with ``sil`` the exported C
compiled and called through ctypes (:mod:`surrogate.verify.sil`). The
simulations run through the DoE runner (local pool or Dask, resumable trial
store).

The report gives, with 95 % intervals (Wilson for fractions, bootstrap for
means): the fraction of points where the table is no worse than the baseline
on the scalarised objective it minimised
(:class:`~surrogate.verify.scoring.Scorer`; scores within
:data:`~surrogate.verify.frames.TIE_TOLERANCE` of each other are a tie), each
metric's improvement, crossing, travel-overrun and tip-over rates, and the
closed-loop prediction error of every surrogate (in all and between each pair
of fitted heights; the landing pitch's over the points that landed on their
wheels, the trials its surfaces are fitted on) and the coverage of the
surrogates' 95 % intervals on the same points (``surrogate.verify.coverage``).
An optional sweep repeats a subset of the points at other noise levels and damper lags.

A table that carries a flight law (``meta["flight"]``) runs it in the table's
closed loop from take-off to touchdown (the exported C every control period with
``sil`` and a compiler, else its Python twin), and a third arm runs the
baseline's decisions with the law (``law_arm``); the summary's ``landing``
entry then holds the landing verdict (:mod:`surrogate.verify.landing`) and,
with ``landing_sweep_points``, the landing sweep
(:mod:`surrogate.verify.landing_sweep`).
"""

from __future__ import annotations

import logging
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

from surrogate.checks import check_seed
from surrogate.control import ControllerSpec, table_fallbacks
from surrogate.crossing_table import check_table
from surrogate.errors import InputError
from surrogate.verify.coverage import interval_coverage, predict_intervals, verify_interval_kind
from surrogate.verify.frames import (
    BALLISTIC,
    EXTRA_METRICS,
    IMPROVEMENTS,
    METRICS,
    TIE_TOLERANCE,
    fraction,
    level_frame,
    mean_ci,
)
from surrogate.verify.landing import landing_checks, landing_summary
from surrogate.verify.landing_sweep import landing_levels, landing_sweep_rows
from surrogate.verify.options import VerifyOptions
from surrogate.verify.points import verify_points
from surrogate.verify.prediction import error_by_band, metric_name, predict, prediction_errors
from surrogate.verify.report import VerifyReport
from surrogate.verify.scoring import Scorer
from surrogate.verify.trials import (
    controller_specs,
    flight_sha256,
    simulate_in_process,
    simulate_with_runner,
)

__all__ = ["verify_table", "NO_COMPILER"]

log = logging.getLogger(__name__)

NO_COMPILER = ("no C compiler found ($CC, cc or gcc): software in the loop uses the Python "
               "lookup; install one or set CC to verify the exported C")
"""The note of a verification asked for software in the loop on a machine without a compiler."""


def verify_table(table, options: VerifyOptions | None = None, *, fits=None, sim_config=None,
                 simulate=None, table_path=None, jobs: int | None = None,
                 scheduler: str | None = None, store=None, work_dir=None,
                 progress: bool | None = None, retry_failed: bool = False) -> VerifyReport:
    """Simulate seeded points in closed loop with the table and with the baseline (and,
    with a flight law, the baseline's decisions with the law).

    Parameters
    ----------
    table : CrossingTable
    options : VerifyOptions, optional
        Points and seed, the closed loop (detection distance, damper lag, noise),
        software in the loop and the sweep (points repeated at every other noise
        level and damper lag).
    fits : FitSet-like, optional
        Surrogates whose predictions are compared with the simulation (without
        them, the table's own predicted columns are interpolated).
    sim_config : SimConfig, optional
        Simulator configuration.
    simulate : callable, optional
        ``simulate(trial, config) -> dict``: a stand-in simulator run in this
        process, the decision taken from the true speed; a trial that runs the
        flight law has ``trial["flight"]`` (``"python"`` or ``"c"``) (default: the
        bundled simulator in closed loop, through the DoE runner).
    table_path : path, optional
        The table's CSV, read by the worker processes (default: a copy in
        ``work_dir``).
    jobs, scheduler, store :
        As for :func:`surrogate.doe.run_campaign`.
    work_dir : path, optional
        Where the runner writes its dataset and, by default, its store
        (default: a temporary directory).
    progress : bool, optional
        Progress bar of the runner.
    retry_failed : bool
        Run again the stored trials that failed (those that failed because the
        C lookup could not be built are run again in any case).

    Returns
    -------
    VerifyReport
    """
    opts = options or VerifyOptions()
    n, seed = opts.points, opts.seed
    if n < 1:
        raise InputError(f"--points must be at least 1, got {n}")
    check_seed(seed)
    check_table(table)
    if sim_config is None:
        from surrogate.sim.config import SimConfig

        sim_config = SimConfig()
    opts.loop().check()
    levels = opts.sweep_levels()
    r = sim_config.vehicle.wheel_radius_m
    vc, ho = verify_points(table, n, seed, r)
    z = np.random.default_rng([seed, 1]).standard_normal((n, 2))
    m_sweep = min(int(opts.sweep_points), n) if len(levels) > 1 else 0
    lookup_kind, notes = _lookup_kind(table, opts.sil)
    law = _law(table, lookup_kind, opts.law_arm)
    cav_max = _cav_max(table)
    run = _Run(simulate, table, sim_config, work_dir, table_path, jobs, scheduler, store,
               progress, retry_failed)
    tmp = None
    try:
        if run.work_dir is None and simulate is None:
            tmp = tempfile.TemporaryDirectory(prefix="surrogate-verify-")
            run.work_dir = tmp.name
        run.table_path, table_sha = _table_file(table, table_path, run.work_dir, simulate)
        trials, index = _trials(vc, ho, z, levels, m_sweep, table_sha, lookup_kind, cav_max,
                                law)
        rows = run(trials, sim_config)
        land_sweep = _landing_sweep(opts, law, trials, rows, sim_config, run, notes)
    finally:
        if tmp is not None:
            tmp.cleanup()
    n_ctrl = len(index)
    per_level = {}
    for (li, _k), row in zip(index, rows[:n_ctrl], strict=True):
        per_level.setdefault(li, []).append(row)
    base_rows = rows[n_ctrl:n_ctrl + n]
    law_rows = rows[n_ctrl + n:] if law["arm"] else None
    scorer = Scorer(table)
    df = level_frame(vc, ho, per_level[0], base_rows, scorer, law_rows=law_rows,
                     landing=bool(law["kind"]))
    summary, sweep_rows = _summary(df, fits, table, opts, levels, m_sweep, per_level,
                                   base_rows, scorer, lookup_kind, cav_max, r)
    if law["kind"]:
        summary["landing"] = _landing(df, table, seed, law, summary, land_sweep)
        summary["landing"]["cav_max_ns_mm"] = cav_max
    for k in range(len(df)):
        log.debug("point %d/%d: vc %.3g m/s, hO %.4g m, status %s / %s", k + 1, n, vc[k], ho[k],
                  df["status"].iloc[k], df["status_baseline"].iloc[k])
    return VerifyReport(df, summary, pd.DataFrame(sweep_rows), notes)


class _Run:
    """Simulates trials with a configuration: the stand-in in this process, or the runner
    (a configuration other than the main one in its own folder of the work folder)."""

    def __init__(self, simulate, table, sim_config, work_dir, table_path, jobs, scheduler,
                 store, progress, retry_failed):
        self.simulate, self.table, self.main_config = simulate, table, sim_config
        self.work_dir, self.table_path = work_dir, table_path
        self.runner = dict(jobs=jobs, scheduler=scheduler, store=store, progress=progress,
                           retry_failed=retry_failed)

    def __call__(self, trials, config, name=None) -> list[dict]:
        if self.simulate is not None:
            return _in_process(self.simulate, trials, self.table, config)
        work = self.work_dir if name is None else Path(self.work_dir) / name
        r = self.runner
        return simulate_with_runner(trials, config, work, self.table_path, r["jobs"],
                                    r["scheduler"], r["store"], r["progress"], r["retry_failed"])


def _in_process(simulate, trials, table, config) -> list[dict]:
    """Rows of ``trials`` from the stand-in ``simulate``; a trial that runs the flight law
    passes it on as the trial's ``flight`` (``"python"`` or ``"c"``)."""
    groups: dict = {}
    for i, t in enumerate(trials):
        groups.setdefault((t.get("controller") or {}).get("flight", ""), []).append(i)
    rows: list = [None] * len(trials)
    for flight, idx in groups.items():
        sim = simulate
        if flight:
            def sim(trial, cfg, _f=flight):
                return simulate({**trial, "flight": _f}, cfg)
        for i, row in zip(idx, simulate_in_process(sim, [trials[i] for i in idx], table,
                                                    config), strict=True):
            rows[i] = row
    return rows


def _law(table, lookup_kind: str, law_arm: bool) -> dict:
    """The flight law the trials run: ``kind`` (``""`` without one, else ``"c"`` with the C
    lookup, else ``"python"``), its ``digest`` and whether the law ``arm`` runs."""
    digest = flight_sha256(table)
    if not digest:
        return {"kind": "", "digest": "", "arm": False}
    return {"kind": "c" if lookup_kind == "c" else "python", "digest": digest,
            "arm": bool(law_arm)}


def _landing_sweep(opts, law, trials, rows, sim_config, run, notes) -> dict:
    """The landing sweep's rows and notes (none without a flight law or swept points)."""
    m = min(int(opts.landing_sweep_points), int(opts.points))
    if not law["kind"] or m == 0:
        return {"rows": [], "notes": []}
    levels, level_notes = landing_levels(opts, sim_config)
    notes += level_notes
    return {"rows": landing_sweep_rows(trials[:m], levels, rows[:m], opts.seed, run),
            "notes": level_notes}


def _landing(df, table, seed, law, summary, sweep) -> dict:
    """The landing verdict: per-arm statistics, the fallback fraction, the checks, the sweep."""
    arms = ("table", "baseline") + (("law",) if law["arm"] else ())
    out = landing_summary(df, table, seed, arms)
    out["checks"] = landing_checks(out, summary["no_worse"])
    out["pass"] = all(c["pass"] for c in out["checks"])
    out["flight_law"] = {"c": "exported C (shared library, ctypes), every control period",
                         "python": "Python twin, every control period"}[law["kind"]]
    out["sweep"], out["sweep_notes"] = sweep["rows"], sweep["notes"]
    if law["arm"]:
        for name, col in (("crossed", "crossed"), ("travel_overrun", "dxw_exceeds_limit"),
                          ("tipped_over", "tipped_over")):
            summary["rates"][name]["law"] = fraction(df[f"{col}_law"])
    return out


def _lookup_kind(table, sil: bool) -> tuple[str, list]:
    """``"c"`` when the C export builds (with ``sil``), else ``"python"``; and the notes."""
    if not sil:
        return "python", []
    from surrogate.verify.sil import CompilerMissing, load_lookup

    try:
        load_lookup(table)  # built, checked and loaded here: a failure is one line, not n trials
    except CompilerMissing:
        return "python", [NO_COMPILER]
    return "c", []


def _cav_max(table) -> float:
    """The maximum damping: the initial c_AV of every trial and the baseline's."""
    _codes, cav_fb, _tau, _policy = table_fallbacks(table)
    return float(table.meta.get("config", {}).get("damper", {}).get("cav_max_ns_mm", cav_fb))


def _table_file(table, table_path, work_dir, simulate):
    """The table's CSV for the workers and its digest (a copy in ``work_dir`` if needed)."""
    table_sha = table.meta.get("table_sha256_read") or table.meta.get("table_sha256")
    if simulate is None and (table_path is None or table_sha is None):
        Path(work_dir).mkdir(parents=True, exist_ok=True)
        table_path, _ = table.to_csv(Path(work_dir) / "verified_table.csv")
        from surrogate.optimise import read_table

        table_sha = read_table(table_path).meta["table_sha256_read"]
    return table_path, table_sha or "in-memory"


def _trials(vc, ho, z, levels, m_sweep, table_sha, lookup_kind, cav_max, law):
    """The controlled trials of every level, then the baseline's, then (with the law arm)
    the law's; (level, point) of each controlled trial."""
    trials, index = [], []
    for li, lv in enumerate(levels):
        m = len(vc) if li == 0 else m_sweep
        for k, spec in enumerate(controller_specs(table_sha, lookup_kind, cav_max, lv, z[:m],
                                                  law["kind"], law["digest"])):
            trials.append({"ho_m": float(ho[k]), "vc_m_s": float(vc[k]),
                           "cav_ns_mm": cav_max, "tau_nm": None, "controller": spec})
            index.append((li, k))
    # the baseline through the same loop: detection, lag, maximum damping, hold-speed
    loop = levels[0]
    arms = [ControllerSpec(
        table_sha256="baseline", lookup="baseline",
        detection_distance_m=float(loop.detection_distance_m),
        damper_time_constant_s=float(loop.damper_time_constant_s),
        initial_cav_ns_mm=cav_max).to_dict()]
    if law["arm"]:  # the baseline's decisions with the table's law
        arms.append(ControllerSpec(
            table_sha256=table_sha, lookup="baseline", flight=law["kind"],
            flight_sha256=law["digest"], detection_distance_m=float(loop.detection_distance_m),
            damper_time_constant_s=float(loop.damper_time_constant_s),
            initial_cav_ns_mm=cav_max).to_dict())
    for spec in arms:
        trials += [{"ho_m": float(ho[k]), "vc_m_s": float(vc[k]), "cav_ns_mm": cav_max,
                    "tau_nm": None, "controller": spec} for k in range(len(vc))]
    return trials, index


def _sweep_rows(df, vc, ho, levels, m_sweep, per_level, base_rows, scorer, seed, n_noise):
    """One row per level: the fraction no worse and the mean score improvement."""
    out = []
    for li, lv in enumerate(levels):
        if li > 0 and m_sweep == 0:
            break
        m = m_sweep or len(vc)  # every level on the same points
        d = df.iloc[:m] if li == 0 else level_frame(vc[:m], ho[:m], per_level[li],
                                                     base_rows[:m], scorer)
        okl = (d["status"] == "ok").to_numpy() & (d["status_baseline"] == "ok").to_numpy()
        fr = fraction(d["no_worse"].to_numpy(bool))
        mi = mean_ci(d.loc[okl, "improvement_score"], seed)
        out.append({"level": li, "kind": "main" if li == 0 else (
            "noise" if li <= n_noise else "lag"), "n": m,
            "sigma_ho_m": lv.sigma_ho_m, "sigma_vc_m_s": lv.sigma_vc_m_s,
            "damper_time_constant_s": lv.damper_time_constant_s,
            "no_worse": fr["fraction"], "no_worse_lo": fr["lo"], "no_worse_hi": fr["hi"],
            "improvement_score": mi["mean"], "improvement_score_lo": mi["lo"],
            "improvement_score_hi": mi["hi"]})
    return out


def _coverage(df, fits, table, pred, compared, wheel_radius_m):
    """The coverage of the fits' 95 % intervals at the points (None without fits, or
    fits without intervals)."""
    if fits is None or not hasattr(fits, "predict_interval"):
        return None
    kind = verify_interval_kind(fits, table)
    cols = [df[c].to_numpy(float) for c in ("vc_m_s", "ho_m", "cav_ns_mm", "tau_nm")]
    intervals = predict_intervals(fits, *cols, tuple(pred), kind)
    return interval_coverage(df, intervals, compared, np.asarray(fits.ho_levels_m, float),
                             wheel_radius_m, kind)


def _summary(df, fits, table, opts, levels, m_sweep, per_level, base_rows, scorer,
             lookup_kind, cav_max, wheel_radius_m):
    """The summary mapping of the run and its sweep rows (prediction columns added to ``df``)."""
    seed, loop = opts.seed, levels[0]
    # the landing metrics the fits hold, and the ballistic pitch rate a table with a flight
    # law minimises (the pitch rate of its objective: pitch_metric of the optimiser)
    metrics = METRICS + tuple(m for m in (*EXTRA_METRICS, BALLISTIC)
                              if fits is not None and m in df
                              and any(metric_name(fits, m, c) for c in (True, False)))
    pred, source = predict(fits, table, df["vc_m_s"].to_numpy(float), df["ho_m"].to_numpy(float),
                           df["cav_ns_mm"].to_numpy(float), df["tau_nm"].to_numpy(float),
                           metrics)
    perr, compared = prediction_errors(df, pred, seed)
    perr_bands = ({} if fits is None else
                  error_by_band(df, compared, pred, np.asarray(fits.ho_levels_m, float),
                                wheel_radius_m))
    coverage = _coverage(df, fits, table, pred, compared, wheel_radius_m)
    ok = (df["status"] == "ok").to_numpy() & (df["status_baseline"] == "ok").to_numpy()
    nw = fraction(df["no_worse"].to_numpy(bool))
    si = mean_ci(df.loc[ok, "improvement_score"], seed)
    nw.update(mean_improvement=si["mean"], mean_improvement_lo=si["lo"],
              mean_improvement_hi=si["hi"])
    rates = {name: {"table": fraction(df[col]), "baseline": fraction(df[f"{col}_baseline"])}
             for name, col in (("crossed", "crossed"), ("travel_overrun", "dxw_exceeds_limit"),
                               ("tipped_over", "tipped_over"))}
    vc, ho = df["vc_m_s"].to_numpy(float), df["ho_m"].to_numpy(float)
    sweep_rows = _sweep_rows(df, vc, ho, levels, m_sweep, per_level, base_rows, scorer, seed,
                             len(opts.sweep_sigma_ho_m))
    summary = {
        "n_points": int(opts.points), "seed": int(seed), "prediction_source": source,
        "lookup": {"c": "exported C (shared library, ctypes)", "python": "Python"}[lookup_kind],
        "loop": {"detection_distance_m": loop.detection_distance_m,
                 "damper_time_constant_s": loop.damper_time_constant_s,
                 "sigma_ho_m": loop.sigma_ho_m, "sigma_vc_m_s": loop.sigma_vc_m_s},
        "n_failed": int((~ok).sum()),
        "objective": f"{scorer.method}, weights {', '.join(f'{w:g}' for w in scorer.weights)}; "
                     f"normalisation: {scorer.source}",
        "no_worse": nw,
        "improvement": {k: mean_ci(df.loc[ok, f"improvement_{k}"], seed) for k in IMPROVEMENTS},
        "rates": rates,
        "policy_constant_fraction": float((df["torque_policy"] == "constant").mean()),
        "prediction_error": perr,
        "prediction_error_by_band": perr_bands,
        "interval_coverage": coverage,
        "baseline": f"c_AV = {cav_max:g} N s/mm (maximum damping), hold-speed torque, "
                    "through the same closed loop",
        "tie_tolerance": TIE_TOLERANCE,
        "sweep": sweep_rows,
    }
    return summary, sweep_rows

