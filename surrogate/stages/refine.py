"""The refine stage: rounds of trials chosen from the closed loop's errors.

Each round selects a batch (:func:`surrogate.doe.sequential.choose_batch`) from the
last verification, runs it as a resumable campaign, refits on every trial so far,
re-optimises and re-verifies on its own seeded points. Its options are the study's
``[refine]`` table, :class:`RefineOptions`.
"""

from __future__ import annotations

import dataclasses
import json
import logging
import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from surrogate._typedconfig import ConfigMapping, check_fields, replace, spec
from surrogate.errors import InputError

__all__ = ["RefineOptions", "refine_rounds", "ROUND_COLUMNS", "refine_figure"]

log = logging.getLogger(__name__)

#: The metrics whose closed-loop error drives and measures the rounds.
METRICS = ("delta_ec_j", "pitch_rate_t2_rad_s", "cdwo_s", "dxw_max_m", "landing_pitch_deg",
           "pitch_rate_ballistic_rad_s")
#: The columns of rounds.csv before the per-metric ones.
ROUND_COLUMNS = ("round", "trials_round", "trials_spent", "n_levels", "new_level_m",
                 "tip_over_rate", "fallback_share", "seconds")


@dataclass(frozen=True)
class RefineOptions(ConfigMapping):
    """The study's ``[refine]`` table: rounds of trials where the closed loop is wrong."""

    budget_trials: int = spec(0, doc="Trials in all rounds, beyond the main job's (0: no "
                                     "refinement).", range=(0, 100000))
    rounds: int = spec(4, doc="Refinement rounds.", range=(1, 100))
    per_round: int = spec(0, doc="Trials per round (0: budget_trials / rounds).",
                          range=(0, 100000))
    seed: int = spec(0, doc="Seed of the batches.", range=(0, None))
    new_level_trials: int = spec(85, doc="Trials a new fitted height gets (a Table-1 level's "
                                         "25 hold-speed and a campaign level's 60 constant-"
                                         "torque trials; 0: no new heights).",
                                 range=(0, 100000))
    min_band_pct_wr: float = spec(5.0, doc="A band between fitted heights narrower than "
                                           "this (% of the wheel radius) is not split.",
                                  range=(0.0, 100.0))
    min_distance: float = spec(0.1, doc="Least distance between two trials of a round at "
                                        "one height and policy (scaled vc, log c_AV, tau).",
                               range=(0.0, 2.0))
    combine: str = spec("max", doc="A point's residual over the metrics.",
                        choices=("max", "sum"))
    verify_points: int = spec(200, doc="Closed-loop points of each round's verification.",
                              range=(1, 100000))
    verify_seed: int = spec(1000, doc="Seed of round 1's points (round k: verify_seed + k "
                                      "- 1).", range=(0, None))

    def __post_init__(self):
        check_fields(self)
        if self.budget_trials and self.trials_per_round < 1:
            raise InputError(f"refine.rounds = {self.rounds} leaves no trial per round of "
                             f"budget_trials = {self.budget_trials}; give fewer rounds or a "
                             "larger budget")
        if self.per_round > self.budget_trials:
            raise InputError(f"refine.per_round = {self.per_round} exceeds budget_trials = "
                             f"{self.budget_trials}; lower per_round or raise the budget")

    @property
    def enabled(self) -> bool:
        return self.budget_trials > 0

    @property
    def trials_per_round(self) -> int:
        return self.per_round or self.budget_trials // self.rounds

    def round_budgets(self) -> list[int]:
        """Trials of each round: per_round until the budget is spent."""
        out, left = [], self.budget_trials
        for _ in range(self.rounds):
            n = min(self.trials_per_round, left)
            if n < 1:
                break
            out.append(n)
            left -= n
        return out


def _read_verify(csv_path) -> tuple:
    import pandas as pd

    path = Path(csv_path)
    summary = json.loads(path.with_suffix(".summary.json").read_text())
    return pd.read_csv(path), summary


def _residuals(points, combine) -> np.ndarray:
    from surrogate.doe.sequential import point_residuals
    from surrogate.surfaces.dataset import lands_on_wheels

    # the points the prediction error compares: simulations that ran, and the landing
    # pitch where the vehicle landed on its wheels (its surfaces are fitted on those)
    ok = (points["status"] == "ok").to_numpy() if "status" in points else np.ones(len(points), bool)
    errors, values = {}, {}
    for m in METRICS:
        if f"error_{m}" not in points:
            continue
        sel = ok.copy()
        if m == "landing_pitch_deg" and "lands_on_wheels" in points:
            sel &= lands_on_wheels(points).to_numpy()
        errors[m] = np.where(sel, points[f"error_{m}"].to_numpy(float), np.nan)
        values[m] = np.where(sel, points[m].to_numpy(float), np.nan)
    return point_residuals(errors, values, combine)


def _width_fn(fits, points, combine):
    """Relative interval width of the fits at candidates: per metric, width over the
    metric's mean |value|; combined over the metrics like the residuals."""
    from surrogate.surfaces.dataset import tau_metric

    kind = "conformal" if "conformal" in getattr(fits, "interval_kinds", ()) else "observation"
    scales = {m: float(np.nanmean(np.abs(points[m].to_numpy(float)))) for m in fits.metrics
              if m in points and not m.endswith("_tau")}

    def width(ho, vc, cav, tau):
        cols = []
        for m, scale in scales.items():
            if not scale > 0:
                continue
            w = np.zeros(ho.size)
            for h in np.unique(ho):
                for hold in (True, False):
                    sel = (ho == h) & (np.isnan(tau) == hold)
                    if not sel.any():
                        continue
                    name = m if hold or tau_metric(m) not in fits.metrics else tau_metric(m)
                    X = np.column_stack([vc[sel], cav[sel]] + ([] if name == m else [tau[sel]]))
                    lo, hi = fits.predict_interval(name, float(h), X, 0.95, kind=kind)
                    w[sel] = (hi - lo) / scale
            cols.append(np.nan_to_num(w, nan=0.0))
        if not cols:
            return np.ones(ho.size)
        stack = np.column_stack(cols)
        return stack.max(axis=1) if combine == "max" else stack.sum(axis=1)

    return width


def search_box(study_campaign_box: dict | None, has_torque: bool):
    """The batch's factor ranges: the campaign's and the paper design's."""
    from surrogate.doe.sequential import SearchBox

    box = SearchBox(torque=has_torque)
    if study_campaign_box:
        box = SearchBox(**{k: tuple(v) for k, v in study_campaign_box.items()},
                        torque=has_torque)
    return box


def _round_row(r, n_round, spent, fits, table, summary, new_level, seconds) -> dict:
    row = {"round": r, "trials_round": n_round, "trials_spent": spent,
           "n_levels": int(fits.ho_levels_m.size),
           "new_level_m": math.nan if new_level is None else new_level,
           "tip_over_rate": summary.get("rates", {}).get("tipped_over", {}).get(
               "table", {}).get("fraction", math.nan),
           "fallback_share": _fallback_share(table), "seconds": round(seconds, 3)}
    err = summary.get("prediction_error", {})
    cov = (summary.get("interval_coverage") or {}).get("metrics", {})
    for m in METRICS:
        row[f"error_{m}"] = err.get(m, {}).get("rel_mean_abs", math.nan)
        if m in cov:
            row[f"coverage_{m}"] = cov[m].get("coverage", math.nan)
    return row


def _fallback_share(table) -> float:
    """Share of the table's cells that hold the fallback (no admissible point)."""
    flags = table.frame["feasible"].astype(str).str.lower().isin(("true", "1"))
    return float(1.0 - flags.mean()) if len(flags) else math.nan


def _table_of(table):
    from surrogate.crossing_table import read_table

    return read_table(table) if isinstance(table, (str, Path)) else table


@dataclass(frozen=True)
class RefineInputs:
    """What the rounds start from and run with (the main job's results and options)."""

    data: object  # the fitted trials (DataFrame)
    fits: object  # FitSet of the main job
    table: object  # its table (CrossingTable or CSV)
    verify_csv: Path  # its verification
    fit_options: object
    optimise_config: object
    verify_options: object
    doe_options: object
    design_config: object = None  # SimConfig the trials run under
    verify_sim_config: object = None
    flight: dict | None = None
    box: object = None  # SearchBox
    wheel_radius_m: float = 0.0745
    jobs: int | None = None
    scheduler: str | None = None
    progress: bool | None = None


def refine_rounds(inputs: RefineInputs, options: RefineOptions, out_dir) -> list[dict]:
    """Run the refinement rounds into ``out_dir``; the rows of rounds.csv.

    Round 0 is the main job (its verification, no trial spent). Round ``k`` writes
    ``round_k/`` (batch.csv, trials.csv and its store, fits.json, table.csv, verify.csv);
    an interrupted round rerun re-uses its stored trials. The last round's fits and
    table are copied to ``fits.json`` and ``table.csv`` (+ meta) in ``out_dir``; with
    decision models, ``fits.calibrated.json`` holds the last fits calibrated on the last
    round's closed loop only.
    """
    import pandas as pd

    from surrogate.doe import read_dataset

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    verify_csv, fits, table, data = inputs.verify_csv, inputs.fits, inputs.table, inputs.data
    points, summary = _read_verify(verify_csv)
    frames, checked = [points], [fits]  # each closed loop and the fits checked on it
    rows = [_round_row(0, 0, 0, fits, _table_of(table), summary, None, 0.0)]
    details = [{"round": 0, "prediction_error_by_band": summary.get("prediction_error_by_band"),
                "interval_coverage": summary.get("interval_coverage")}]
    spent = 0
    for r, n in enumerate(options.round_budgets(), start=1):
        t0 = time.perf_counter()
        rdir = out / f"round_{r}"
        rdir.mkdir(exist_ok=True)
        batch = _select(points, fits, options, inputs, n, r)
        trials, simulated = _run_batch(batch, rdir, inputs)
        data = pd.concat([data, read_dataset(trials)], ignore_index=True)
        fits, table, points, summary = _refit_verify(data, rdir, inputs, options, r,
                                                     frames, checked)
        frames.append(points)
        checked.append(fits)
        spent += len(batch.points)
        rows.append(_round_row(r, len(batch.points), spent, fits, table, summary,
                               batch.new_level_m, time.perf_counter() - t0))
        details.append({"round": r, "new_level_m": batch.new_level_m, "band": batch.band,
                        "band_scores": batch.band_scores, "n_new_level": batch.n_new_level,
                        "n_existing": batch.n_existing, "n_simulated": simulated,
                        "prediction_error_by_band": summary.get("prediction_error_by_band"),
                        "interval_coverage": summary.get("interval_coverage")})
        log.info("refine round %d: %d trials (%d so far)", r, len(batch.points), spent)
    _write_outputs(out, rows, details, out / f"round_{len(rows) - 1}")
    if len(rows) > 1 and getattr(fits, "decision", None) is not None:
        _final_calibration(fits, points, out / "fits.calibrated.json")
    return rows


def _final_calibration(fits, points, path: Path) -> None:
    """The last fits calibrated on the last round's closed loop alone, scored by them.

    That closed loop is the one calibration set exchangeable with a later check of the
    refined table: the same fits and table, and no trial was chosen next to its points
    (refinement stops after it). The earlier loops were scored by earlier, coarser fits,
    whose scores are distributed otherwise.
    """
    from surrogate.verify.calibration import calibrate_fits

    calibrate_fits(fits, [points])
    fits.to_json(path)


def _select(points, fits, options, inputs, n, r):
    from surrogate.doe.sequential import choose_batch

    residual = _residuals(points, options.combine)
    cols = {k: points[k].to_numpy(float) for k in ("ho_m", "vc_m_s", "cav_ns_mm")}
    tau = points["tau_nm"].to_numpy(float)
    if "torque_policy" in points:
        tau = np.where(points["torque_policy"].astype(str) == "constant", tau, np.nan)
    cols["tau_nm"] = tau
    box = dataclasses.replace(inputs.box, torque=bool(fits.has_torque_factor))
    return choose_batch(cols, residual, fits.ho_levels_m, budget=n, box=box,
                        new_level_trials=options.new_level_trials, seed=options.seed + r,
                        width=_width_fn(fits, points, options.combine),
                        min_distance=options.min_distance,
                        min_band_m=options.min_band_pct_wr / 100 * inputs.wheel_radius_m)


def _run_batch(batch, rdir, inputs) -> tuple[Path, int]:
    """The batch as a points design, run as a resumable campaign (store beside it); the
    dataset and the number of trials simulated now (not found in the store)."""
    import pandas as pd

    from surrogate.doe import points_design
    from surrogate.stages.doe import run_doe

    frame = pd.DataFrame(batch.points, columns=["ho_m", "vc_m_s", "cav_ns_mm", "tau_nm"])
    from surrogate._atomic import write_text

    write_text(rdir / "batch.csv", frame.to_csv(index=False, float_format="%.10g"))
    design = points_design(batch.points, config=inputs.design_config, name=rdir.name,
                           source=str(rdir / "batch.csv"))
    trials = rdir / "trials.csv"
    result = run_doe(design, trials, inputs.doe_options)
    return trials, int(result.n_simulated)


def _refit_verify(data, rdir, inputs, options, r, frames, checked):
    from surrogate.stages.fit import fit_dataset
    from surrogate.stages.optimise import optimise_fits
    from surrogate.stages.verify import verify_closed_loop

    fits = fit_dataset(data, inputs.fit_options, out=rdir / "fits.json")
    if getattr(fits, "decision", None) is not None:
        # the decision models' intervals calibrated on every earlier closed loop, each
        # scored with the fits checked on it (this round's trials lie next to its points):
        # the round's robust rules use them, and its verification checks them on new points
        from surrogate.verify.calibration import calibrate_fits

        calibrate_fits(fits, frames, scored_by=checked)
        fits.to_json(rdir / "fits.json")
    table = optimise_fits(fits, inputs.optimise_config, out=rdir / "table.csv",
                          flight=inputs.flight)
    vopts = replace(inputs.verify_options, points=options.verify_points,
                    seed=options.verify_seed + r - 1, sweep_points=0, landing_sweep_points=0,
                    mdf_points=0)
    report = verify_closed_loop(rdir / "table.csv", vopts, fits=fits,
                                sim_config=inputs.verify_sim_config, out=rdir / "verify.csv",
                                jobs=inputs.jobs, scheduler=inputs.scheduler,
                                progress=inputs.progress)
    return fits, table, report.points, report.summary


def _write_outputs(out: Path, rows, details, last: Path) -> None:

    import pandas as pd

    from surrogate._atomic import write_set

    frame = pd.DataFrame(rows)
    write_set({out / "rounds.csv": frame.to_csv(index=False, float_format="%.10g"),
               out / "rounds.json": json.dumps({"rounds": rows, "details": details},
                                               indent=1, default=_plain)})
    if last.name != "round_0":  # the last round's fits and table, written as one set
        write_set({out / name: (last / name).read_text()
                   for name in ("fits.json", "table.csv", "table.meta.json")
                   if (last / name).is_file()})
    refine_figure(frame, out / "refine.png")


def refine_figure(frame, path) -> None:
    """Error (and coverage, when measured) against trials spent, one line per metric."""
    from surrogate._atomic import write_text
    from surrogate._plotting import png, pyplot

    plt = pyplot()

    cov = [c for c in frame.columns if c.startswith("coverage_")]
    fig, axes = plt.subplots(1, 2 if cov else 1, figsize=(10 if cov else 6, 4), squeeze=False)
    for c in (c for c in frame.columns if c.startswith("error_")):
        axes[0, 0].plot(frame["trials_spent"], frame[c], marker="o",
                        label=c.removeprefix("error_"))
    axes[0, 0].set(xlabel="trials spent beyond the main job",
                   ylabel="closed-loop relative mean |error|", title="prediction error")
    axes[0, 0].legend(fontsize=7)
    for c in cov:
        axes[0, 1].plot(frame["trials_spent"], frame[c], marker="o",
                        label=c.removeprefix("coverage_"))
    if cov:
        axes[0, 1].set(xlabel="trials spent beyond the main job", ylabel="interval coverage",
                       title="coverage")
        axes[0, 1].legend(fontsize=7)
    fig.tight_layout()
    write_text(path, png(fig))
    plt.close(fig)


def _plain(x):
    if hasattr(x, "item"):
        return x.item()
    if isinstance(x, tuple):
        return list(x)
    raise TypeError(f"{type(x).__name__} is not JSON serialisable")
