"""The flight law in the float C export: ``<prefix>_flight_reset`` and ``<prefix>_flight_step``.

Generated into ``<prefix>_table.h`` / ``<prefix>_table.c`` when the table
carries a flight law (``table.meta["flight"]``,
:mod:`surrogate.control.flight_meta`). The function computes the law of
:mod:`surrogate.control.flight` operation by operation in single precision,
with the constants of :class:`~surrogate.control.flight.FlightConstants`
written as float32 literals, so :class:`~surrogate.control.flight.FlightLaw`
is its bit-exact twin when the C is built without fused multiply-add
(``-ffp-contract=off``) and without flush-to-zero (no ``-ffast-math``). The
non-finite tests read the IEEE-754 bits (they hold under ``-ffast-math``,
where the result is still finite and saturated, though no longer bit-exact).

The law's parameters and the motor line are also extern ``const float``
objects ``<prefix>_flight_<name>`` (read-only, for a calibration tool to read
through the A2L); the step computes with the derived ``static const``
values, so changing a parameter takes a new export.
"""

from __future__ import annotations

from surrogate.control.flight import FLIGHT_PARAM_UNITS
from surrogate.control.flight_meta import MOTOR_KEYS, MOTOR_UNITS, flight_law_of, flight_motor_of
from surrogate.export._common import c_float

__all__ = ["flight_header", "flight_source", "flight_values"]


def flight_values(table) -> list[tuple[str, float, str]]:
    """(name, value, unit) of every parameter and motor-line value of the table's law, or []."""
    law = flight_law_of(table)
    if law is None:
        return []
    motor = flight_motor_of(table.meta["flight"])
    out = [(k, v, FLIGHT_PARAM_UNITS[k]) for k, v in law.params.to_dict().items()]
    return out + [(k, motor[k], MOTOR_UNITS[k]) for k in MOTOR_KEYS]


def flight_header(table, P: str, U: str) -> str:
    """The flight law's declarations for ``<prefix>_table.h`` ("" without a law)."""
    law = flight_law_of(table)
    if law is None:
        return ""
    p, c = law.params, law.constants
    pad = " " * len(f"int {P}_flight_step(")
    decl = "\n".join(f"extern const float {P}_flight_{k}; /* {u} */"
                     for k, _, u in flight_values(table))
    return f"""
/*
 * Flight law ({P}_flight_step): the wheel torque from take-off to touchdown.
 * Call it once every {p.control_period_s:g} s (the control period it was
 * designed for, {1.0 / p.control_period_s:g} Hz) with what the vehicle senses:
 *   pitch_rad         IMU pitch (rad, positive nose-down)
 *   pitch_rate_rad_s  IMU pitch rate (rad/s)
 *   accel_x_m_s2, accel_z_m_s2  IMU specific force, body frame (m/s^2)
 *   wheel_front_rad_s, wheel_rear_rad_s  axle speeds relative to the chassis (rad/s)
 * It returns 1 while the vehicle flies (write *torque_nm, N m per wheel, to the
 * drive), 0 on the ground (*torque_nm = 0; the ground controller drives).
 * Take-off: |a|^2 < {c.takeoff2!r} m^2/s^4 for {c.debounce_periods} periods in a row;
 * touchdown: |a|^2 > {c.landing2!r}, or {c.max_air_periods} periods in the air.
 * Attitude phase (air periods 1..{max(c.recover_periods - 1, 0)}):
 *   tau = kp (pitch - pitch_target) + kd pitch_rate;
 * then recovery: tau = -kw (mean wheel speed - its value at take-off).
 * Saturation: tau is clipped to the motor line at both axles' speeds:
 *   [max(-brake, -stall - k w), min(limit, stall - k w)], k = stall / no-load.
 * Non-finite inputs: a NaN/inf specific force leaves the detection as it is;
 * a NaN/inf wheel speed in the air gives 0 N m; a NaN/inf pitch or rate in
 * the attitude phase gives 0 N m clipped to the line. The torque is always
 * finite. No allocation, no libm, single precision only; all state is in
 * *s (call {P}_flight_reset once before the first step).
 */
typedef struct {{
    float ground_speed_rad_s; /* mean wheel speed at take-off */
    float candidate_rad_s;    /* its value at the start of the take-off window */
    uint32_t low_periods;     /* periods of the take-off window so far */
    uint32_t air_periods;     /* periods in the air so far */
    uint8_t airborne;         /* 1 from take-off to touchdown */
    uint8_t armed;            /* 0 after letting go in the air, until a ground reading */
}} {P}_flight_state;

extern const uint32_t {P}_flight_state_bytes; /* sizeof({P}_flight_state) */
{decl}

void {P}_flight_reset({P}_flight_state *s);
int {P}_flight_step({P}_flight_state *s, float pitch_rad, float pitch_rate_rad_s,
{pad}float accel_x_m_s2, float accel_z_m_s2, float wheel_front_rad_s,
{pad}float wheel_rear_rad_s, float *torque_nm);
"""


def _constants(table, P: str) -> str:
    c = flight_law_of(table).constants
    floats = {k: getattr(c, k) for k in ("kp", "kd", "target", "neg_kw", "takeoff2", "landing2",
                                         "tau0", "neg_tau0", "slope", "lim", "neg_brake")}
    lines = [f"static const float {P}_fl_{k} = {c_float(v)};" for k, v in floats.items()]
    lines += [f"static const uint32_t {P}_fl_{k} = {int(getattr(c, k))}u;"
              for k in ("debounce_periods", "recover_periods", "max_air_periods")]
    return "\n".join(lines)


def flight_source(table, P: str, U: str) -> str:
    """The flight law's definitions for ``<prefix>_table.c`` ("" without a law)."""
    if flight_law_of(table) is None:
        return ""
    objs = "\n".join(f"const float {P}_flight_{k} = {c_float(v)}; /* {u} */"
                     for k, v, u in flight_values(table))
    return f"""
/* Flight law: parameters (read-only), then the float32 constants it computes with. */
const uint32_t {P}_flight_state_bytes = (uint32_t)sizeof({P}_flight_state);
{objs}

{_constants(table, P)}
""" + _source_helpers(P) + _source_step(P)


def _source_helpers(P: str) -> str:
    return f"""
/* Non-zero when x is NaN (all exponent bits set, a non-zero fraction). */
static int {P}_flight_nan_f(float x)
{{
    uint32_t b;
    memcpy(&b, &x, sizeof b);
    return (b & UINT32_C(0x7FFFFFFF)) > UINT32_C(0x7F800000);
}}

/* The motor line's lowest and highest torque at a finite wheel speed w. */
static void {P}_flight_line(float w, float *lo, float *hi)
{{
    float x = {P}_fl_slope * w;
    float h = {P}_fl_tau0 - x;
    float l = {P}_fl_neg_tau0 - x;
    if (h > {P}_fl_lim) {{
        h = {P}_fl_lim;
    }}
    if (l < {P}_fl_neg_brake) {{
        l = {P}_fl_neg_brake;
    }}
    if (h < l) {{ /* far beyond the no-load speed the back-EMF drives the current to its limit */
        if (w > 0.0f) {{
            h = l;
        }} else {{
            l = h;
        }}
    }}
    *lo = l;
    *hi = h;
}}

void {P}_flight_reset({P}_flight_state *s)
{{
    s->ground_speed_rad_s = 0.0f;
    s->candidate_rad_s = 0.0f;
    s->low_periods = 0u;
    s->air_periods = 0u;
    s->airborne = 0u;
    s->armed = 1u;
}}

/* Take-off detection on the ground from one finite specific-force reading. */
static void {P}_flight_detect({P}_flight_state *s, int low, float w_mean, int w_ok)
{{
    if (!low) {{
        s->armed = 1u;
        s->low_periods = 0u;
        if (w_ok) {{
            s->candidate_rad_s = w_mean;
        }}
        return;
    }}
    if (!s->armed) {{
        return;
    }}
    if (s->low_periods == 0u && w_ok) {{
        s->candidate_rad_s = w_mean;
    }}
    s->low_periods += 1u;
    if (s->low_periods >= {P}_fl_debounce_periods) {{
        s->airborne = 1u;
        s->air_periods = 0u;
        s->low_periods = 0u;
        s->ground_speed_rad_s = s->candidate_rad_s;
    }}
}}

/* The torque the law asks for in the air (before saturation; never NaN). */
static float {P}_flight_command(const {P}_flight_state *s, float pitch_rad,
                                float pitch_rate_rad_s, float w_mean)
{{
    float tau = 0.0f;
    if (s->air_periods < {P}_fl_recover_periods) {{
        if (!{P}_nonfinite_f(pitch_rad) && !{P}_nonfinite_f(pitch_rate_rad_s)) {{
            tau = {P}_fl_kp * (pitch_rad - {P}_fl_target) + {P}_fl_kd * pitch_rate_rad_s;
        }}
    }} else {{
        tau = {P}_fl_neg_kw * (w_mean - s->ground_speed_rad_s);
    }}
    return {P}_flight_nan_f(tau) ? 0.0f : tau;
}}
"""


def _source_step(P: str) -> str:
    return f"""
int {P}_flight_step({P}_flight_state *s, float pitch_rad, float pitch_rate_rad_s,
                    float accel_x_m_s2, float accel_z_m_s2, float wheel_front_rad_s,
                    float wheel_rear_rad_s, float *torque_nm)
{{
    float w_mean = 0.5f * wheel_front_rad_s + 0.5f * wheel_rear_rad_s;
    int w_ok = !{P}_nonfinite_f(w_mean); /* both speeds finite: the halves cannot overflow */
    int a_ok = !{P}_nonfinite_f(accel_x_m_s2) && !{P}_nonfinite_f(accel_z_m_s2);
    float f2 = 0.0f;
    float tau;
    float lo_f;
    float hi_f;
    float lo_r;
    float hi_r;
    float lo;
    float hi;
    if (a_ok) {{
        f2 = accel_x_m_s2 * accel_x_m_s2 + accel_z_m_s2 * accel_z_m_s2;
    }}
    if (!s->airborne) {{
        if (a_ok) {{
            {P}_flight_detect(s, f2 < {P}_fl_takeoff2, w_mean, w_ok);
        }}
    }} else if ((a_ok && f2 > {P}_fl_landing2) || s->air_periods >= {P}_fl_max_air_periods) {{
        s->airborne = 0u;
        s->armed = 0u;
        s->low_periods = 0u;
    }}
    *torque_nm = 0.0f;
    if (!s->airborne) {{
        return 0;
    }}
    s->air_periods += 1u;
    if (!w_ok) {{
        return 1;
    }}
    tau = {P}_flight_command(s, pitch_rad, pitch_rate_rad_s, w_mean);
    {P}_flight_line(wheel_front_rad_s, &lo_f, &hi_f);
    {P}_flight_line(wheel_rear_rad_s, &lo_r, &hi_r);
    lo = (lo_f > lo_r) ? lo_f : lo_r;
    hi = (hi_f < hi_r) ? hi_f : hi_r;
    if (hi < lo) {{ /* no torque lies in both axles' envelopes */
        return 1;
    }}
    if (tau < lo) {{
        tau = lo;
    }}
    if (tau > hi) {{
        tau = hi;
    }}
    *torque_nm = tau;
    return 1;
}}
"""
