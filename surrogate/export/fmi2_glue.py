"""The FMI 2.0 co-simulation interface of the controller, in C: ``<prefix>_fmi2.c``.

The file declares the FMI 2.0 types and functions it defines itself (the
declarations of the standard's ``fmi2Functions.h``, which it skips when that
header was included first: compiled with ``-include fmi2Functions.h`` the
definitions are checked against the standard's prototypes). It calls the
float C export (``<prefix>_table.h``) and nothing else: no libm, no
allocation but the one instance through the environment's
``allocateMemory``.

Value references are the positions in :func:`variables` (from 1). The
lookups (c_AV, τ, policy) are computed from the current vc and hO whenever
they are read (direct feed-through); the flight law is stepped in
``fmi2DoStep``, once for every control period the step covers (a step must
be a whole number of periods), with the sensor inputs set before it.
"""

from __future__ import annotations

__all__ = ["Variable", "variables", "glue_source"]

from typing import NamedTuple


class Variable(NamedTuple):
    """One FMI variable: name, type, causality, unit ("" for none), description."""

    name: str
    type: str
    causality: str
    unit: str
    description: str


_LOOKUP = [
    Variable("vc_m_s", "Real", "input", "m/s", "vehicle speed"),
    Variable("ho_m", "Real", "input", "m", "obstacle (step) height"),
    Variable("cav_ns_mm", "Real", "output", "N.s/mm",
             "optimal front longitudinal damping c_AV at (vc, hO)"),
    Variable("tau_nm", "Real", "output", "N.m", "optimal wheel torque tau per wheel at (vc, hO)"),
    Variable("policy", "Integer", "output", "",
             "torque policy at (vc, hO): 1 apply tau from t1 to t2, 0 hold the speed"),
]
_FLIGHT = [
    Variable("pitch_rad", "Real", "input", "rad", "IMU pitch, positive nose-down"),
    Variable("pitch_rate_rad_s", "Real", "input", "rad/s", "IMU pitch rate"),
    Variable("accel_x_m_s2", "Real", "input", "m/s2", "IMU specific force, body x"),
    Variable("accel_z_m_s2", "Real", "input", "m/s2", "IMU specific force, body z"),
    Variable("wheel_front_rad_s", "Real", "input", "rad/s",
             "front axle speed relative to the chassis"),
    Variable("wheel_rear_rad_s", "Real", "input", "rad/s",
             "rear axle speed relative to the chassis"),
    Variable("flight_active", "Boolean", "output", "",
             "the flight law commands the wheels (take-off to touchdown)"),
    Variable("flight_torque_nm", "Real", "output", "N.m",
             "the flight law's wheel torque per wheel (0 on the ground)"),
]


def variables(with_law: bool) -> list[Variable]:
    """The FMU's variables in value-reference order (1, 2, ...)."""
    return _LOOKUP + (_FLIGHT if with_law else [])


_DECLS = r"""
#ifndef fmi2Functions_h /* the standard's header, when included first, declares all this */
#if defined(__GNUC__)
#define FMI2_Export __attribute__((visibility("default")))
#else
#define FMI2_Export
#endif
typedef void *fmi2Component;
typedef void *fmi2ComponentEnvironment;
typedef void *fmi2FMUstate;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef char fmi2Char;
typedef const fmi2Char *fmi2String;
typedef char fmi2Byte;
#define fmi2True 1
#define fmi2False 0
typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;
typedef enum { fmi2ModelExchange, fmi2CoSimulation } fmi2Type;
typedef enum { fmi2DoStepStatus, fmi2PendingStatus, fmi2LastSuccessfulTime,
               fmi2Terminated } fmi2StatusKind;
typedef void (*fmi2CallbackLogger)(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String,
                                   fmi2String, ...);
typedef void *(*fmi2CallbackAllocateMemory)(size_t, size_t);
typedef void (*fmi2CallbackFreeMemory)(void *);
typedef void (*fmi2StepFinished)(fmi2ComponentEnvironment, fmi2Status);
typedef struct {
    const fmi2CallbackLogger logger;
    const fmi2CallbackAllocateMemory allocateMemory;
    const fmi2CallbackFreeMemory freeMemory;
    const fmi2StepFinished stepFinished;
    const fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;
#define fmi2TypesPlatform "default"
#define fmi2Version "2.0"
#endif
"""


def _state(P: str, law: bool) -> str:
    inputs = "vr == 1u || vr == 2u" + (" || (vr >= 6u && vr <= 11u)" if law else "")
    flight = (f"    {P}_flight_state law;\n    int active;\n    float torque;\n"
              "    double period_s;\n" if law else "")
    return f"""
#define N_VARS {len(variables(law))}u
typedef struct {{
    fmi2CallbackFunctions cb;
    const char *name;   /* the instance name (not copied: the environment keeps it) */
    double in[N_VARS + 1u]; /* the Real inputs by value reference */
    double time_s;
{flight}}} Instance;

/* x rounded to the nearest float, +-inf beyond its range (no undefined conversion). */
static float to_f32(double x)
{{
    static const uint32_t inf_bits = UINT32_C(0x7F800000);
    float inf;
    memcpy(&inf, &inf_bits, sizeof inf);
    if (x >= 0x1.ffffffp+127) {{
        return inf;
    }}
    if (x <= -0x1.ffffffp+127) {{
        return -inf;
    }}
    return (float)x;
}}

static void say(const Instance *m, fmi2Status status, const char *text)
{{
    if (m->cb.logger != NULL) {{
        m->cb.logger(m->cb.componentEnvironment, m->name, status, "logError", "%s", text);
    }}
}}

static int is_input(fmi2ValueReference vr)
{{
    return {inputs};
}}
"""


_INFO = r"""
FMI2_Export const char *fmi2GetTypesPlatform(void)
{
    return fmi2TypesPlatform;
}

FMI2_Export const char *fmi2GetVersion(void)
{
    return fmi2Version;
}

FMI2_Export fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n,
                                           const fmi2String categories[])
{
    (void)c;
    (void)on;
    (void)n;
    (void)categories;
    return fmi2OK;
}
"""


def _lifecycle(P: str, law: bool, guid: str, period_s: float) -> str:
    reset = f"    {P}_flight_reset(&m->law);\n    m->active = 0;\n    m->torque = 0.0f;\n" \
        if law else ""
    period = f"    m->period_s = {period_s!r};\n" if law else ""
    return f"""
static void restart(Instance *m)
{{
    unsigned k;
    for (k = 0u; k <= N_VARS; ++k) {{
        m->in[k] = 0.0;
    }}
    m->time_s = 0.0;
{reset}}}

FMI2_Export fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid,
                                          fmi2String resources, const fmi2CallbackFunctions *cb,
                                          fmi2Boolean visible, fmi2Boolean logging)
{{
    Instance *m;
    (void)resources;
    (void)visible;
    (void)logging;
    if (cb == NULL || cb->allocateMemory == NULL || cb->freeMemory == NULL) {{
        return NULL;
    }}
    if (type != fmi2CoSimulation || guid == NULL || strcmp(guid, "{guid}") != 0) {{
        if (cb->logger != NULL) {{
            cb->logger(cb->componentEnvironment, name, fmi2Error, "logError",
                       "%s", "{P}: co-simulation only, with the GUID of its modelDescription.xml");
        }}
        return NULL;
    }}
    m = (Instance *)cb->allocateMemory(1u, sizeof(Instance));
    if (m == NULL) {{
        return NULL;
    }}
    memcpy((void *)&m->cb, cb, sizeof m->cb);
    m->name = name;
{period}    restart(m);
    return m;
}}

FMI2_Export void fmi2FreeInstance(fmi2Component c)
{{
    Instance *m = (Instance *)c;
    if (m != NULL) {{
        m->cb.freeMemory(m);
    }}
}}

FMI2_Export fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tol_defined,
                                           fmi2Real tol, fmi2Real start, fmi2Boolean stop_defined,
                                           fmi2Real stop)
{{
    (void)tol_defined;
    (void)tol;
    (void)stop_defined;
    (void)stop;
    ((Instance *)c)->time_s = start;
    return fmi2OK;
}}

FMI2_Export fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{{
    (void)c;
    return fmi2OK;
}}

FMI2_Export fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{{
    (void)c;
    return fmi2OK;
}}

FMI2_Export fmi2Status fmi2Terminate(fmi2Component c)
{{
    (void)c;
    return fmi2OK;
}}

FMI2_Export fmi2Status fmi2Reset(fmi2Component c)
{{
    restart((Instance *)c);
    return fmi2OK;
}}
"""


def _access(P: str, law: bool) -> str:
    real_out = ("""        case 13u:
            value[k] = (double)m->torque;
            break;
""" if law else "")
    bool_out = ("        if (vr[k] == 12u) {\n            value[k] = m->active;\n"
                "            continue;\n        }\n" if law else "")
    return f"""
FMI2_Export fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                   fmi2Real value[])
{{
    const Instance *m = (const Instance *)c;
    float vc = to_f32(m->in[1]);
    float ho = to_f32(m->in[2]);
    size_t k;
    for (k = 0u; k < n; ++k) {{
        if (is_input(vr[k])) {{
            value[k] = m->in[vr[k]];
            continue;
        }}
        switch (vr[k]) {{
        case 3u:
            value[k] = (double){P}_cav(vc, ho);
            break;
        case 4u:
            value[k] = (double){P}_tau(vc, ho);
            break;
{real_out}        default:
            say(m, fmi2Error, "fmi2GetReal: no Real variable with this value reference");
            return fmi2Error;
        }}
    }}
    return fmi2OK;
}}

FMI2_Export fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                      fmi2Integer value[])
{{
    const Instance *m = (const Instance *)c;
    size_t k;
    for (k = 0u; k < n; ++k) {{
        if (vr[k] != 5u) {{
            say(m, fmi2Error, "fmi2GetInteger: the only Integer is policy (value reference 5)");
            return fmi2Error;
        }}
        value[k] = {P}_policy(to_f32(m->in[1]), to_f32(m->in[2]));
    }}
    return fmi2OK;
}}

FMI2_Export fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                      fmi2Boolean value[])
{{
    const Instance *m = (const Instance *)c;
    size_t k;
    for (k = 0u; k < n; ++k) {{
{bool_out}        say(m, fmi2Error, "fmi2GetBoolean: no Boolean with this value reference");
        (void)value;
        return fmi2Error;
    }}
    return fmi2OK;
}}

FMI2_Export fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                   const fmi2Real value[])
{{
    Instance *m = (Instance *)c;
    size_t k;
    for (k = 0u; k < n; ++k) {{
        if (!is_input(vr[k])) {{
            say(m, fmi2Error, "fmi2SetReal: only the Real inputs can be set");
            return fmi2Error;
        }}
        m->in[vr[k]] = value[k];
    }}
    return fmi2OK;
}}
"""


def _unsupported() -> str:
    sigs = {
        "fmi2GetString": "fmi2Component c, const fmi2ValueReference vr[], size_t n, "
                         "fmi2String value[]",
        "fmi2SetInteger": "fmi2Component c, const fmi2ValueReference vr[], size_t n, "
                          "const fmi2Integer value[]",
        "fmi2SetBoolean": "fmi2Component c, const fmi2ValueReference vr[], size_t n, "
                          "const fmi2Boolean value[]",
        "fmi2SetString": "fmi2Component c, const fmi2ValueReference vr[], size_t n, "
                         "const fmi2String value[]",
        "fmi2GetFMUstate": "fmi2Component c, fmi2FMUstate *s",
        "fmi2SetFMUstate": "fmi2Component c, fmi2FMUstate s",
        "fmi2FreeFMUstate": "fmi2Component c, fmi2FMUstate *s",
        "fmi2SerializedFMUstateSize": "fmi2Component c, fmi2FMUstate s, size_t *size",
        "fmi2SerializeFMUstate": "fmi2Component c, fmi2FMUstate s, fmi2Byte bytes[], size_t size",
        "fmi2DeSerializeFMUstate": "fmi2Component c, const fmi2Byte bytes[], size_t size, "
                                   "fmi2FMUstate *s",
        "fmi2GetDirectionalDerivative": "fmi2Component c, const fmi2ValueReference unknown[], "
                                        "size_t n_unknown, const fmi2ValueReference known[], "
                                        "size_t n_known, const fmi2Real dv_known[], "
                                        "fmi2Real dv_unknown[]",
        "fmi2SetRealInputDerivatives": "fmi2Component c, const fmi2ValueReference vr[], "
                                       "size_t n, const fmi2Integer order[], "
                                       "const fmi2Real value[]",
        "fmi2GetRealOutputDerivatives": "fmi2Component c, const fmi2ValueReference vr[], "
                                        "size_t n, const fmi2Integer order[], fmi2Real value[]",
        "fmi2CancelStep": "fmi2Component c",
        "fmi2GetStatus": "fmi2Component c, const fmi2StatusKind s, fmi2Status *value",
        "fmi2GetRealStatus": "fmi2Component c, const fmi2StatusKind s, fmi2Real *value",
        "fmi2GetIntegerStatus": "fmi2Component c, const fmi2StatusKind s, fmi2Integer *value",
        "fmi2GetBooleanStatus": "fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value",
        "fmi2GetStringStatus": "fmi2Component c, const fmi2StatusKind s, fmi2String *value",
    }
    out = []
    for name, args in sigs.items():
        params = [a.strip().split()[-1].lstrip("*").split("[")[0] for a in args.split(",")]
        unused = "\n".join(f"    (void){p};" for p in params[1:])
        out.append(f"""
FMI2_Export fmi2Status {name}({args})
{{
{unused}
    say((const Instance *)c, fmi2Error, "{name}: not supported by this FMU");
    return fmi2Error;
}}
""")
    return "".join(out)


def _do_step(P: str, law: bool) -> str:
    body = f"""    double periods = h / m->period_s;
    long k;
    long n = (long)(periods + 0.5);
    if (!(h > 0.0) || n < 1L || periods - (double)n > 1e-6 || (double)n - periods > 1e-6) {{
        say(m, fmi2Error, "fmi2DoStep: the step must be a whole number of control periods "
                          "of the flight law (see the DefaultExperiment stepSize)");
        return fmi2Error;
    }}
    for (k = 0L; k < n; ++k) {{
        float torque = 0.0f;
        m->active = {P}_flight_step(&m->law, to_f32(m->in[6]), to_f32(m->in[7]),
                                    to_f32(m->in[8]), to_f32(m->in[9]), to_f32(m->in[10]),
                                    to_f32(m->in[11]), &torque);
        m->torque = torque;
    }}
""" if law else "    if (!(h >= 0.0)) {\n        return fmi2Error;\n    }\n"
    return f"""
FMI2_Export fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean discard)
{{
    Instance *m = (Instance *)c;
    (void)discard;
{body}    m->time_s = t + h;
    return fmi2OK;
}}
"""


def glue_source(P: str, guid: str, period_s: float | None) -> str:
    """``<prefix>_fmi2.c`` for symbol prefix ``P`` (``period_s``: the law's, None without one)."""
    law = period_s is not None
    return (f"""/* {P}_fmi2.c: the FMI 2.0 co-simulation interface of {P}_table.h. */
#include <stddef.h>
#include <stdint.h>
#include <string.h>
#include "{P}_table.h"
""" + _DECLS + _state(P, law) + _INFO + _lifecycle(P, law, guid, period_s or 0.0) + _access(P, law)
            + _unsupported() + _do_step(P, law))
