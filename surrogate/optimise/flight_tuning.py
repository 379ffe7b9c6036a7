"""The flight law's parameters, chosen on simulated crossings.

:func:`tune_flight_law` runs a small set of crossings at which the vehicle flies
(``ho_wr`` x ``vc_m_s`` at one c_AV, hold-speed) with every candidate setting of
the law (:class:`~surrogate.control.flight.FlightLawParams`) through the DoE
engine (parallel, stored, resumable), and picks the setting with, in this order,
the most crossings, the fewest tip-overs, the most landings on the wheels and the smallest mean
|landing pitch| over the landings on the wheels. The search is coordinate-wise
over the law's grid (:class:`FlightTuningGrid`): each parameter in turn takes
the value that scores best with the others at their current values (a tie
keeps the current value, else the first of the tied); the run without the law
is scored beside them as the reference. The score of every
candidate is kept, per speed too: a per-speed best that beats the global
setting at its speed shows where a per-cell setting would pay.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from surrogate.errors import InputError

__all__ = ["FlightTuningGrid", "FlightTuning", "tune_flight_law", "score_rows"]


@dataclass(frozen=True)
class FlightTuningGrid:
    """The crossings the law is tuned on and the values each parameter may take."""

    ho_wr: tuple[float, ...] = (0.25, 0.5, 0.8)
    vc_m_s: tuple[float, ...] = (6.0, 9.0, 12.0)
    cav_ns_mm: float = 1.6
    search: tuple[tuple[str, tuple[float, ...]], ...] = (
        ("recover_after_s", (0.1, 0.2, 0.35, 2.0)),
        ("pitch_target_rad", (-0.15, 0.0, 0.15)),
        ("kp_nm_rad", (2.0, 5.0, 20.0)),
    )


@dataclass
class FlightTuning:
    """The chosen setting and the score of every candidate.

    Attributes
    ----------
    params : FlightLawParams
        The chosen setting.
    candidates : list of dict
        Every candidate run: its parameters, its score and its score per speed.
    reference : dict
        The score of the crossings without the law.
    """

    params: object
    candidates: list = field(default_factory=list)
    reference: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        """A plain mapping (the flight stage's JSON)."""
        return {"params": self.params.to_dict(), "reference": self.reference,
                "candidates": self.candidates}


def score_rows(rows) -> dict:
    """The score of a set of crossing rows: tip-overs, landings on wheels, landing pitch.

    Examples
    --------
    >>> score_rows([{"tipped_over": True, "lands_on_wheels": False, "landing_pitch_deg": 150.0},
    ...             {"tipped_over": False, "lands_on_wheels": True, "landing_pitch_deg": -4.0}])
    {'trials': 2, 'crossed': 2, 'tipped_over': 1, 'lands_on_wheels': 1, \
'mean_abs_landing_pitch_deg': 4.0}
    """
    tipped = sum(bool(r["tipped_over"]) for r in rows)
    crossed = sum(bool(r.get("crossed", True)) for r in rows)
    wheels = [r for r in rows if bool(r["lands_on_wheels"])]
    pitch = [abs(float(r["landing_pitch_deg"])) for r in wheels
             if math.isfinite(float(r["landing_pitch_deg"]))]
    return {"trials": len(rows), "crossed": int(crossed), "tipped_over": int(tipped),
            "lands_on_wheels": len(wheels),
            "mean_abs_landing_pitch_deg": round(float(np.mean(pitch)), 6) if pitch else math.nan}


def _rank(score: dict) -> tuple:
    pitch = score["mean_abs_landing_pitch_deg"]
    return (-score["crossed"], score["tipped_over"], -score["lands_on_wheels"],
            pitch if math.isfinite(pitch) else math.inf)


def _run(cfg, grid: FlightTuningGrid, work: Path, name: str, run: dict) -> list[dict]:
    from surrogate.doe import full_factorial, read_dataset
    from surrogate.doe.runner import run_campaign

    design = full_factorial({"ho_wr": list(grid.ho_wr), "vc_m_s": list(grid.vc_m_s),
                             "cav_ns_mm": [grid.cav_ns_mm]}, config=cfg)
    res = run_campaign(design, work / f"{name}.csv", **run)
    return read_dataset(res.out).to_dict("records")


def _scored(rows, params: dict | None) -> dict:
    per_speed = {}
    for v in sorted({float(r["vc_m_s"]) for r in rows}):
        per_speed[f"{v:g}"] = score_rows([r for r in rows if float(r["vc_m_s"]) == v])
    return {"params": params, "score": score_rows(rows), "per_speed": per_speed}


def tune_flight_law(sim_config, grid: FlightTuningGrid | None = None, *, work, jobs=None,
                    scheduler=None, store=None, progress=None) -> FlightTuning:
    """Choose the flight law's parameters on simulated crossings.

    Parameters
    ----------
    sim_config : SimConfig
        The vehicle; its ``flight`` section is the starting setting.
    grid : FlightTuningGrid, optional
        Crossings and candidate values (default: :class:`FlightTuningGrid`).
    work : path
        Directory of the candidates' datasets (and of the trial store by default).
    jobs, scheduler, store, progress
        Where and how visibly the trials run (as :func:`surrogate.doe.run_campaign`).

    Returns
    -------
    FlightTuning
    """
    from surrogate.control.flight import FlightLawParams

    grid = grid or FlightTuningGrid()
    known = {f.name for f in dataclasses.fields(FlightLawParams)}
    for name, values in grid.search:
        if name not in known or not values:
            raise InputError(f"flight tuning: search parameter must be one of "
                             f"{', '.join(sorted(known))} with at least one value, got {name!r}")
    work = Path(work)
    work.mkdir(parents=True, exist_ok=True)
    run = dict(jobs=jobs, scheduler=scheduler, progress=progress,
               store=Path(store) if store is not None else work / "trials.sqlite",
               command="surrogate run (flight tuning)")
    off = dataclasses.replace(sim_config, flight=dataclasses.replace(sim_config.flight,
                                                                      enabled=False))
    out = FlightTuning(params=sim_config.flight.params())
    out.reference = _scored(_run(off, grid, work, "no_law", run), None)
    current = out.params.to_dict()
    seen: dict = {}
    for name, values in grid.search:
        best = None
        start = current[name]
        for value in sorted(values, key=lambda x: x != start):  # the current value first
            trial = {**current, name: float(value)}
            key = tuple(sorted(trial.items()))
            if key not in seen:
                cfg = dataclasses.replace(sim_config, flight=dataclasses.replace(
                    sim_config.flight, enabled=True, **trial))
                seen[key] = _scored(_run(cfg, grid, work, f"law_{len(seen)}", run), trial)
                out.candidates.append(seen[key])
            if best is None or _rank(seen[key]["score"]) < _rank(best["score"]):
                best = seen[key]
        current = dict(best["params"])
    out.params = FlightLawParams.from_dict(current)
    return out
