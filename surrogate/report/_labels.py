"""Words and units for the column names and keys the stages write.

* :func:`human` -- the label of a column or key, with its unit.
* :func:`human_value` -- a categorical value (policy, outcome, binding) in words.

Examples
--------
>>> human("delta_ec_j"), human("cdwo_s_baseline"), human("tau_nm")
('ΔEc (J)', 'CDWO, baseline (s)', 'τ (N m)')
>>> human("error_delta_ec_j"), human_value("tipped_over"), human_value("cav_min;dxw")
('prediction error of ΔEc (J)', 'tip-over', 'c_AV at its minimum, wheel travel limit')
"""

from __future__ import annotations

__all__ = ["LABELS", "VALUES", "human", "human_value"]

#: The label (with unit) of each column or key the report shows.
LABELS = {
    "vc_m_s": "vc (m/s)", "ho_m": "hO (m)", "ho_mm": "hO (mm)", "cav_ns_mm": "c_AV (Ns/mm)",
    "cav_baseline_ns_mm": "c_AV of the baseline (Ns/mm)", "tau_nm": "τ (N m)",
    "torque_policy": "torque policy", "feasible": "feasible", "binding": "binding constraints",
    "reason": "fallback reason", "tau_source": "τ from", "tau_min_nm": "τ min (N m)",
    "tau_max_nm": "τ max (N m)", "delta_ec_j": "ΔEc (J)",
    "pitch_rate_t2_rad_s": "pitch rate at t2 (rad/s)",
    "abs_pitch_rate_t2_rad_s": "|pitch rate at t2| (rad/s)", "cdwo_s": "CDWO (s)",
    "dxw_max_m": "Δx_w max (m)", "dxw_margin_m": "travel margin (m)",
    "dxw_limit_m": "travel limit (m)", "score": "score", "p_cross": "P(cross)",
    "p_tip": "P(tip-over)", "status": "status", "crossed": "crossed",
    "dxw_exceeds_limit": "travel over the limit", "tipped_over": "tipped over",
    "lands_on_wheels": "lands on wheels", "landing_pitch_deg": "landing pitch (deg)",
    "max_abs_pitch_deg": "largest |pitch| (deg)", "airborne_s": "airborne (s)",
    "speed_loss_m_s": "speed loss (m/s)", "no_worse": "no worse than the baseline",
    "improvement_score": "improvement of the score",
    "pitch_rate_ballistic_rad_s": "ballistic pitch rate (rad/s)",
    "best": "best model", "best_cv_rmse": "CV RMSE of the best model",
    "reference": "reference model", "reference_cv_rmse": "CV RMSE of the reference model",
    "reference_is_best": "the reference is the best",
    "apogee_m": "apogee (m)", "tau_max_applied_nm": "largest τ applied (N m)",
    "n": "n", "metric": "metric", "model": "model", "rmse": "RMSE",
}

#: Categorical values in words.
VALUES = {
    "constant": "constant τ", "hold-speed": "hold speed", "tipped_over": "tip-over",
    "crossed": "crossing", "none": "none", "cav_min": "c_AV at its minimum",
    "cav_max": "c_AV at its maximum", "dxw": "wheel travel limit", "p_tip": "P(tip-over)",
    "p_cross": "P(cross)", "baseline": "kept the baseline", "grip": "grip",
    "tau_max": "τ at its maximum", "tau_max_grip": "τ at the grip's maximum",
    "tau_min": "τ at its minimum", "rule": "rule", "optimised": "optimised",
    "fallback": "fallback", "ok": "ok", "True": "yes", "False": "no",
}


def _binding_words() -> dict:
    from surrogate.optimise.plots import BINDING_WORDS

    return BINDING_WORDS


def human(key: str) -> str:
    """The label of a column or key, with its unit (the key itself if unknown).

    Suffixes ``_baseline``, ``_law`` and ``_predicted`` and prefixes
    ``improvement_`` and ``error_`` are put in words around the base label.
    """
    key = str(key)
    if key in LABELS:
        return LABELS[key]
    for prefix, words in (("improvement_", "improvement of "), ("error_", "prediction error of ")):
        if key.startswith(prefix) and key[len(prefix):] in LABELS:
            return words + LABELS[key[len(prefix):]]
    for suffix, words in (("_baseline", "baseline"), ("_law", "baseline decisions and the law"),
                          ("_predicted", "predicted")):
        if key.endswith(suffix) and key[: -len(suffix)] in LABELS:
            base = LABELS[key[: -len(suffix)]]
            if base.endswith(")"):
                name, unit = base.rsplit(" (", 1)
                return f"{name}, {words} ({unit}"
            return f"{base}, {words}"
    if "@" in key:
        return human(key.split("@")[0]) + " (constant τ)"
    return key.replace("_", " ")


def human_value(value) -> str:
    """A categorical value in words; ``;``-joined lists item by item."""
    text = str(value)
    if ";" in text:
        return ", ".join(human_value(v) for v in text.split(";"))
    return VALUES.get(text, _binding_words().get(text, text))
