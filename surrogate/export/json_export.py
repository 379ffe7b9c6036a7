"""JSON export: ``crossing_table.json``, the table with its breakpoints, units and provenance.

The document (schema version :data:`JSON_SCHEMA_VERSION`) states the lookup
semantics: bilinear, clamped, the fallback for a non-finite input for c_AV
and τ; for the torque policy the nearest breakpoint cell on each axis, a
point on a midpoint ``(bp[k] + bp[k+1]) / 2`` going to the upper cell, the
policy fallback for a non-finite input. A table with a flight law adds
``flight_law``: its parameters, the motor line and their units.
"""

from __future__ import annotations

import json

from surrogate.crossing_table import POLICY_CODES, fallbacks, policy_codes, policy_fallback
from surrogate.crossing_table import provenance as _provenance
from surrogate.export._common import check_float32_breakpoints
from surrogate.export.flight_params import flight_json

__all__ = ["JSON_SCHEMA_VERSION", "table_dict", "json_text", "files", "POLICY_LOOKUP_RULE"]

JSON_SCHEMA_VERSION = 1

#: The torque-policy rule, as the JSON states it.
POLICY_LOOKUP_RULE = (
    "nearest breakpoint on each axis: cell k+1 when the input, in float32, is >= the float32 "
    "midpoint (bp[k] + bp[k+1]) / 2 (a tie goes up); a non-finite input returns the fallback; "
    "tau_nm applies where 'constant'")


def table_dict(table) -> dict:
    """The JSON document of a table (schema version :data:`JSON_SCHEMA_VERSION`)."""
    cav_fb, tau_fb = fallbacks(table)  # checks the table
    check_float32_breakpoints(table)  # the policy rule it states is in float32
    return {
        "schema": "surrogate.crossing_table.export",
        "schema_version": JSON_SCHEMA_VERSION,
        "layout": "row-major: values[i_vc][j_ho]",
        "interpolation": "bilinear; inputs clamped to the breakpoint range; a non-finite input "
                         "returns the fallback",
        "breakpoints": {"vc_m_s": table.vc_m_s.tolist(), "ho_m": table.ho_m.tolist()},
        "arrays": {
            "cav_ns_mm": table.grid("cav_ns_mm").astype(float).tolist(),
            "tau_nm": table.grid("tau_nm").astype(float).tolist(),
            "feasible": table.grid("feasible").astype(bool).tolist(),
        },
        "units": {"vc_m_s": "m/s", "ho_m": "m", "cav_ns_mm": "N s/mm", "tau_nm": "N m"},
        "fallback": {"cav_ns_mm": cav_fb, "tau_nm": tau_fb},
        "provenance": _provenance(table),
        **_policy_json(table),
        **flight_json(table),
    }


def _policy_json(table) -> dict:
    """The torque policy of the JSON export: names per cell, their codes, the fallback."""
    codes = policy_codes(table)
    names = {v: k for k, v in POLICY_CODES.items()}
    fb = policy_fallback(table)
    return {"torque_policy": {
        "values": [[names[int(c)] for c in row] for row in codes],
        "encoding": dict(POLICY_CODES),
        "lookup": POLICY_LOOKUP_RULE,
        "fallback": names[fb],
    }}


def json_text(table) -> str:
    """The text of ``crossing_table.json`` (strict JSON: no NaN or infinity)."""
    return json.dumps(table_dict(table), indent=1, allow_nan=False) + "\n"


def files(table, prefix: str = "crossing", *, addresses=None, fits=None) -> dict[str, str]:
    """File name -> text of the ``json`` format (its name takes no prefix)."""
    return {"crossing_table.json": json_text(table)}
