"""The flight law's parameters in the data exports: CSV, JSON, DCM, A2L and MATLAB.

Each function returns nothing (an empty text, list or mapping) for a table
without a flight law, so those exports stay as they are. The values are the
parameters of ``table.meta["flight"]`` (:mod:`surrogate.control.flight_meta`)
and the drive's motor line, each with its unit; the C export computes with
them in single precision (:mod:`surrogate.export.cflight`).
"""

from __future__ import annotations

import re

from surrogate.checks import finite_number
from surrogate.control.flight_meta import MOTOR_KEYS
from surrogate.export.cflight import flight_values

__all__ = ["flight_csv", "flight_json", "flight_dcm", "flight_a2l", "flight_mat",
           "FLIGHT_LAW_RULE"]

#: The law, in one sentence, as the JSON and MATLAB exports state it.
FLIGHT_LAW_RULE = (
    "<prefix>_flight_step of the float C, once per control_period_s: take-off when "
    "|specific force| < takeoff_accel_m_s2 for debounce_s, touchdown when it exceeds "
    "landing_accel_m_s2 or after max_air_s; torque kp (pitch - pitch_target) + kd pitch_rate "
    "until recover_after_s in the air, then -kw (mean wheel speed - its value at take-off); "
    "saturated to the motor line at both axles' speeds; single precision")


def flight_csv(table) -> dict[str, str]:
    """``{"crossing_flight.csv": text}`` (name, value, unit per line), or {} without a law."""
    vals = flight_values(table)
    if not vals:
        return {}
    lines = ["name,value,unit"] + [f"{k},{v:.17g},{u}" for k, v, u in vals]
    return {"crossing_flight.csv": "\n".join(lines) + "\n"}


def flight_json(table) -> dict:
    """``{"flight_law": {...}}`` for the JSON document, or {} without a law."""
    vals = flight_values(table)
    if not vals:
        return {}
    params = [x for x in vals if x[0] not in MOTOR_KEYS]
    motor = [x for x in vals if x[0] in MOTOR_KEYS]
    return {"flight_law": {
        "function": "<prefix>_flight_step (float C export)",
        "rule": FLIGHT_LAW_RULE,
        "params": {k: v for k, v, _ in params},
        "motor": {k: v for k, v, _ in motor},
        "units": {k: u for k, _, u in vals},
    }}


def flight_dcm(table, prefix: str) -> list[str]:
    """``FESTWERT`` blocks ``<prefix>_flight_<name>`` (value, unit), or [] without a law."""
    out = []
    for k, v, u in flight_values(table):
        out += [f"FESTWERT {prefix}_flight_{k}", f'   LANGNAME "Flight law {k}"',
                f'   EINHEIT_W "{u}"', f"   WERT {finite_number(v, 'DCM value'):.9g}", "END",
                ""]
    return out


def _cm_name(unit: str) -> str:
    return "CM_flight_" + (re.sub(r"[^A-Za-z0-9]+", "_", unit).strip("_") or "none")


def flight_a2l(table, prefix: str, addresses=None) -> tuple[list[str], list[str]]:
    """(conversions, objects) of the A2L: READ_ONLY ``VALUE`` characteristics, or ([], []).

    Each value is the ``const float`` object ``<prefix>_flight_<name>`` of
    ``<prefix>_table.c``. With ``addresses`` (symbol -> address or an ELF
    symbol with ``.address``), only the objects found in it are described.
    """
    vals = flight_values(table)
    if not vals:
        return [], []
    conv = []
    for u in dict.fromkeys(u for _, _, u in vals):
        conv += [f'    /begin COMPU_METHOD {_cm_name(u)} "flight law parameter in {u}"',
                 f'      IDENTICAL "%10.6" "{u}"', "    /end COMPU_METHOD"]
    conv += ["    /begin RECORD_LAYOUT RL_VALUE_FLOAT32_IEEE",
             "      FNC_VALUES 1 FLOAT32_IEEE ROW_DIR DIRECT", "    /end RECORD_LAYOUT"]
    objs = []
    for k, v, u in vals:
        sym = f"{prefix}_flight_{k}"
        if addresses is not None and sym not in addresses:
            continue
        a = 0 if addresses is None else addresses[sym]
        a = int(getattr(a, "address", a))
        lim = max(abs(float(v)), 1.0) * 1e6
        objs += [f'    /begin CHARACTERISTIC {sym} "flight law {k}" VALUE 0x{a:X} '
                 f"RL_VALUE_FLOAT32_IEEE 0 {_cm_name(u)} {-lim:.9g} {lim:.9g}",
                 "      READ_ONLY", f'      SYMBOL_LINK "{sym}" 0', "    /end CHARACTERISTIC"]
    return conv, objs


def flight_mat(table) -> dict:
    """``flight_law`` (name -> value) and ``flight_law_units`` for the ``.mat``, or {}."""
    vals = flight_values(table)
    if not vals:
        return {}
    return {"flight_law": {k: float(v) for k, v, _ in vals},
            "flight_law_units": {k: u for k, _, u in vals},
            "flight_law_rule": FLIGHT_LAW_RULE}
