"""ASAM DCM 2.0 export for calibration tools: ``<prefix>_table.dcm``.

Maps (``KENNFELD``) of c_AV, τ, the torque policy and the feasibility with vc
on X (``ST/X``, m/s) and hO on Y (``ST/Y``, m), and the fallbacks as
``FESTWERT`` values. c_AV and τ are interpolated bilinearly with clamped
inputs; the policy is the nearest breakpoint cell's on each axis, a point on
the midpoint between two breakpoints taking the upper one. A table with a
flight law adds one ``FESTWERT`` per parameter and motor-line value,
``<prefix>_flight_<name>``, with its unit.
"""

from __future__ import annotations

from surrogate import __version__
from surrogate.checks import finite_number
from surrogate.crossing_table import check_table, fallbacks, policy_codes, policy_fallback
from surrogate.crossing_table import provenance as _provenance
from surrogate.export._common import check_c_prefix
from surrogate.export.flight_params import flight_dcm

__all__ = ["dcm_text", "files"]


def _num(x) -> str:
    return f"{finite_number(x, 'DCM value'):.9g}"


def _lines(key, values, per_line=6, indent="   ") -> list[str]:
    vals = [_num(v) for v in values]
    return [f"{indent}{key}   " + "   ".join(vals[k:k + per_line])
            for k in range(0, len(vals), per_line)]


def _map(table, name: str, lang: str, unit: str, z) -> list[str]:
    """A ``KENNFELD`` block of ``z[i_vc][j_ho]``: vc on X, hO on Y, one ``ST/Y`` per height."""
    L = [f"KENNFELD {name} {table.vc_m_s.size} {table.ho_m.size}", f'   LANGNAME "{lang}"',
         '   EINHEIT_X "m/s"', '   EINHEIT_Y "m"', f'   EINHEIT_W "{unit}"']
    L += _lines("ST/X", table.vc_m_s)
    for j, h in enumerate(table.ho_m):
        L.append(f"   ST/Y   {_num(h)}")
        L += _lines("WERT", z[:, j])
    return L + ["END", ""]


def dcm_text(table, prefix: str = "crossing") -> str:
    """ASAM DCM 2.0 text: maps (KENNFELD) of c_AV, τ, the policy and the feasibility (vc on X,
    hO on Y), and the fallbacks."""
    check_c_prefix(prefix, "DCM name")
    check_table(table)
    prov = _provenance(table)
    cav_fb, tau_fb = fallbacks(table)
    L = [
        f"* DCM file written by surrogate {__version__}",
        f"* table sha256 {prov['table_sha256']}",
        f"* fits sha256 {prov['fits_sha256']}",
        f"* config sha256 {prov['config_sha256']}",
        "* Maps: X = vehicle speed vc (m/s), Y = obstacle height hO (m); bilinear, clamped.",
        "",
        "KONSERVIERUNG_FORMAT 2.0",
        "",
    ]
    L += _map(table, f"{prefix}_cav", "Optimal front longitudinal damping c_AV", "N s/mm",
              table.grid("cav_ns_mm").astype(float))
    L += _map(table, f"{prefix}_tau", "Optimal wheel torque tau per wheel", "N m",
              table.grid("tau_nm").astype(float))
    L += _map(table, f"{prefix}_policy", "Torque policy: 1 constant tau from t1 to t2, 0 "
              "hold-speed; nearest breakpoint, a midpoint goes up", "-", policy_codes(table))
    L += _map(table, f"{prefix}_feasible", "Cell feasibility: 1 optimised, 0 fallback values",
              "-", table.grid("feasible").astype(bool).astype(int))
    for name, lang, unit, val in (
        (f"{prefix}_cav_fallback", "c_AV returned for a non-finite input", "N s/mm", cav_fb),
        (f"{prefix}_tau_fallback", "tau returned for a non-finite input", "N m", tau_fb),
        (f"{prefix}_policy_fallback", "torque policy returned for a non-finite input "
         "(1 constant tau, 0 hold-speed)", "-", policy_fallback(table)),
    ):
        L += [f"FESTWERT {name}", f'   LANGNAME "{lang}"', f'   EINHEIT_W "{unit}"',
              f"   WERT {_num(val)}", "END", ""]
    L += flight_dcm(table, prefix)
    return "\n".join(L)


def files(table, prefix: str = "crossing", *, addresses=None, fits=None) -> dict[str, str]:
    """File name -> text of the ``dcm`` format."""
    return {f"{prefix}_table.dcm": dcm_text(table, prefix)}
