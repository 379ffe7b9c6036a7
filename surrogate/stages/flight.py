"""The flight stage: the landing law's parameters, chosen on simulated crossings.

With ``[flight] enabled`` a study's vehicle runs the flight law
(:mod:`surrogate.control.flight`) from take-off to touchdown in every trial: the
DoE's (so that the surfaces and the tip-over and landing classifiers are fitted
on crossings that use it), the closed-loop check's table runs, and the exports.
With ``tune`` its parameters are chosen first by
:func:`~surrogate.optimise.flight_tuning.tune_flight_law`; without, the study's
``[simulator.flight]`` values are used as they are.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from surrogate._atomic import write_text
from surrogate._typedconfig import ConfigMapping, check_fields, spec, tomlable

__all__ = ["FlightOptions", "choose_flight_law", "flight_config"]


@dataclass(frozen=True)
class FlightOptions(ConfigMapping):
    """The ``[flight]`` table of a study."""

    enabled: bool = spec(False, doc="Run the flight law from take-off to touchdown in every "
                                    "trial of the study but the baseline's.")
    tune: bool = spec(True, doc="Choose the law's parameters on simulated crossings first "
                                "(else the [simulator.flight] values).")
    ho_wr: tuple[float, ...] = spec((0.25, 0.5, 0.8), doc="Obstacle heights of the tuning "
                                    "crossings (fraction of the wheel radius).",
                                    range=(0.01, 2.0))
    vc_m_s: tuple[float, ...] = spec((6.0, 9.0, 12.0), doc="Speeds of the tuning crossings "
                                     "(m/s): where the vehicle flies.", range=(0.1, 30.0))
    cav_ns_mm: float = spec(1.6, doc="c_AV of the tuning crossings (Ns/mm).",
                            range=(0.001, 100.0))
    recover_after_s: tuple[float, ...] = spec(
        (0.1, 0.2, 0.35, 2.0), doc="Candidate times in the air after which the law brings the "
        "wheels back to ground speed (s).", range=(0.0, 10.0))
    pitch_target_rad: tuple[float, ...] = spec(
        (-0.15, 0.0, 0.15), doc="Candidate landing pitch targets (rad, positive nose-down).",
        range=(-1.0, 1.0))
    kp_nm_rad: tuple[float, ...] = spec(
        (2.0, 5.0, 20.0), doc="Candidate pitch gains (N m/rad).", range=(0.0, 1e4))

    def __post_init__(self):
        check_fields(self)

    def grid(self):
        """The tuning grid (:class:`~surrogate.optimise.flight_tuning.FlightTuningGrid`)."""
        from surrogate.optimise.flight_tuning import FlightTuningGrid

        return FlightTuningGrid(ho_wr=tuple(self.ho_wr), vc_m_s=tuple(self.vc_m_s),
                                cav_ns_mm=self.cav_ns_mm,
                                search=(("recover_after_s", tuple(self.recover_after_s)),
                                        ("pitch_target_rad", tuple(self.pitch_target_rad)),
                                        ("kp_nm_rad", tuple(self.kp_nm_rad))))


def flight_config(sim_config, params):
    """``sim_config`` with the flight law enabled at ``params`` (FlightLawParams)."""
    import dataclasses

    return dataclasses.replace(sim_config, flight=dataclasses.replace(
        sim_config.flight, enabled=True, **params.to_dict()))


def choose_flight_law(sim_config, options: FlightOptions, out_dir, *, jobs=None,
                      scheduler=None, progress=None) -> dict:
    """Choose (or take) the flight law and write ``flight.json`` and ``simulator.toml``.

    Parameters
    ----------
    sim_config : SimConfig
        The study's vehicle.
    options : FlightOptions
    out_dir : path
        The stage's directory: ``flight.json`` (the chosen parameters, the score of
        every candidate), ``simulator.toml`` (the vehicle with the chosen law, which
        the later stages simulate) and the candidates' trials.
    jobs, scheduler, progress
        Where and how visibly the trials run.

    Returns
    -------
    dict
        The contents of ``flight.json``.
    """
    import tomli_w

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    if options.tune:
        from surrogate.optimise.flight_tuning import tune_flight_law

        result = tune_flight_law(sim_config, options.grid(), work=out_dir / "trials",
                                 jobs=jobs, scheduler=scheduler, progress=progress).to_dict()
    else:
        result = {"params": sim_config.flight.params().to_dict(), "candidates": [],
                  "reference": {}}
    from surrogate.control.flight import FlightLawParams

    cfg = flight_config(sim_config, FlightLawParams.from_dict(result["params"]))
    write_text(out_dir / "simulator.toml", tomli_w.dumps(tomlable(cfg.to_dict())))
    write_text(out_dir / "flight.json", json.dumps(result, indent=2, sort_keys=True))
    return result
