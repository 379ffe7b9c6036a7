"""The flight law a crossing table carries: ``table.meta["flight"]``.

Layout (absent: the table has no flight law, and its exports are those of a
table without one)::

    {"params": FlightLawParams.to_dict(),
     "motor": {"stall_torque_nm": ..., "no_load_speed_rad_s": ...,
               "torque_limit_nm": ..., "brake_torque_limit_nm": ...}}

``brake_torque_limit_nm`` may be null (the braking limit is then the torque
limit, as in ``surrogate.control.motor.MotorLine``).
"""

from __future__ import annotations

from collections.abc import Mapping

from surrogate.checks import finite_number
from surrogate.control.flight import FlightLaw, FlightLawParams
from surrogate.control.motor import MotorLine
from surrogate.errors import InputError

__all__ = ["MOTOR_KEYS", "MOTOR_UNITS", "flight_meta", "flight_law_of", "flight_motor_of"]

MOTOR_KEYS = ("stall_torque_nm", "no_load_speed_rad_s", "torque_limit_nm",
              "brake_torque_limit_nm")
#: Unit of each motor-line entry of ``meta["flight"]["motor"]``.
MOTOR_UNITS = {"stall_torque_nm": "N m", "no_load_speed_rad_s": "rad/s",
               "torque_limit_nm": "N m", "brake_torque_limit_nm": "N m"}


def flight_meta(params: FlightLawParams, stall_torque_nm: float, no_load_speed_rad_s: float,
                torque_limit_nm: float, brake_torque_limit_nm: float | None = None) -> dict:
    """The ``meta["flight"]`` entry of a law and the drive's motor line.

    Examples
    --------
    >>> m = flight_meta(FlightLawParams(), 6.0, 242.0, 1.2)
    >>> sorted(m), m["motor"]["brake_torque_limit_nm"]
    (['motor', 'params'], 1.2)
    """
    brake = torque_limit_nm if brake_torque_limit_nm is None else brake_torque_limit_nm
    meta = {"params": params.to_dict(),
            "motor": {k: float(v) for k, v in zip(MOTOR_KEYS, (
                stall_torque_nm, no_load_speed_rad_s, torque_limit_nm, brake), strict=True)}}
    flight_motor_of(meta)  # checks the line
    return meta


def flight_motor_of(entry: Mapping) -> dict:
    """The checked motor-line values of a ``meta["flight"]`` entry (the brake limit filled in)."""
    motor = entry.get("motor") if isinstance(entry, Mapping) else None
    if not isinstance(motor, Mapping):
        raise InputError("table metadata flight.motor must be an object with "
                         f"{', '.join(MOTOR_KEYS)}; export the table again")
    out = {}
    for k in MOTOR_KEYS:
        v = motor.get(k)
        if v is None and k == "brake_torque_limit_nm":
            v = out["torque_limit_nm"]
        if v is None:
            raise InputError(f"table metadata flight.motor has no {k}; give the drive's line "
                             f"({', '.join(MOTOR_KEYS)})")
        out[k] = finite_number(v, f"table metadata flight.motor.{k}", 0.0, None,
                               "give the drive's line")
        if out[k] <= 0.0:
            raise InputError(f"table metadata flight.motor.{k} must be positive, got "
                             f"{out[k]:g} {MOTOR_UNITS[k]}; give the drive's line")
    return out


def flight_law_of(table) -> FlightLaw | None:
    """The flight law ``table`` carries (a fresh state machine), or None without one.

    Raises
    ------
    InputError
        A ``meta["flight"]`` entry that is not an object with ``params`` and
        ``motor``, or whose values are out of range.
    """
    entry = getattr(table, "meta", {}).get("flight")
    if entry is None:
        return None
    if not isinstance(entry, Mapping) or not isinstance(entry.get("params"), Mapping):
        raise InputError("table metadata flight must be an object with params and motor "
                         "(see surrogate.control.flight_meta); export the table again")
    motor = flight_motor_of(entry)
    line = MotorLine(motor["stall_torque_nm"], motor["no_load_speed_rad_s"],
                     motor["torque_limit_nm"], motor["brake_torque_limit_nm"])
    return FlightLaw(FlightLawParams.from_dict(entry["params"]), line)
