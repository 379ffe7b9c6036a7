"""CSV export: one matrix per map, the hO breakpoints as the header row, vc in the first column.

``crossing_cav.csv``, ``crossing_tau.csv``, ``crossing_feasible.csv`` and
``crossing_policy.csv`` (the torque-policy codes: 1 constant τ, 0 hold-speed;
the policy of a point is that of the nearest breakpoint cell, a point on a
midpoint between breakpoints taking the upper one, see
:func:`~surrogate.export.interp.lookup_policy`); with a flight law,
``crossing_flight.csv``: its parameters and the motor line, ``name,value,unit``
(:mod:`surrogate.export.flight_params`).
"""

from __future__ import annotations

from surrogate.crossing_table import check_table, policy_codes
from surrogate.export.flight_params import flight_csv

__all__ = ["csv_texts", "files"]


def _matrix(table, z, fmt) -> str:
    lines = ["vc_m_s\\ho_m," + ",".join(f"{h:.17g}" for h in table.ho_m)]
    for v, row in zip(table.vc_m_s, z, strict=True):
        lines.append(f"{v:.17g}," + ",".join(fmt(x) for x in row))
    return "\n".join(lines) + "\n"


def csv_texts(table) -> dict[str, str]:
    """File name -> text of the CSV matrices (rows vc, columns hO)."""
    check_table(table)
    return {
        "crossing_cav.csv": _matrix(table, table.grid("cav_ns_mm"), lambda x: f"{float(x):.17g}"),
        "crossing_tau.csv": _matrix(table, table.grid("tau_nm"), lambda x: f"{float(x):.17g}"),
        "crossing_feasible.csv": _matrix(table, table.grid("feasible"),
                                         lambda x: str(int(bool(x)))),
        "crossing_policy.csv": _matrix(table, policy_codes(table), lambda x: str(int(x))),
        **flight_csv(table),
    }


def files(table, prefix: str = "crossing", *, addresses=None, fits=None) -> dict[str, str]:
    """File name -> text of the ``csv`` format (its names take no prefix)."""
    return csv_texts(table)
