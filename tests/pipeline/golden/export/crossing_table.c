/* crossing_table.c: data and lookups of crossing_table.h (surrogate 0.1.0). */
#include "crossing_table.h"

#include <string.h>

/* The non-finite test reads the IEEE-754 bits: -ffast-math and -Ofast let the
 * compiler assume that no float is NaN or infinite and fold isfinite() away,
 * but they cannot change an integer comparison. */
typedef char crossing_float_is_ieee_binary32[(sizeof(float) == 4u) ? 1 : -1];

/* Non-zero when x is NaN or +-inf (all exponent bits set). */
static int crossing_nonfinite_f(float x)
{
    uint32_t b;
    memcpy(&b, &x, sizeof b);
    return (b & UINT32_C(0x7F800000)) == UINT32_C(0x7F800000);
}

const float crossing_vc_bp[CROSSING_N_VC] = {
    4.0f, 6.0f, 8.0f, 10.0f, 12.0f, 13.0f
};

const float crossing_ho_bp[CROSSING_N_HO] = {
    0.0186250005f, 0.0279374998f, 0.037250001f
};

const float crossing_cav_table[CROSSING_N_VC][CROSSING_N_HO] = {
    {0.400000006f, 0.400000006f, 0.400000006f},
    {0.400000006f, 0.400000006f, 0.400000006f},
    {0.400000006f, 0.400000006f, 0.43809849f},
    {0.400000006f, 0.400000006f, 0.623479068f},
    {0.400000006f, 0.400000006f, 0.844667435f},
    {0.400000006f, 0.400000006f, 0.971063614f}
};

const float crossing_tau_table[CROSSING_N_VC][CROSSING_N_HO] = {
    {0.0f, 0.0f, 0.0f},
    {0.0f, 0.0f, 0.0f},
    {0.0f, 0.0f, 0.0f},
    {0.0f, 0.0f, 0.0f},
    {0.0f, 0.0f, 0.0f},
    {0.0f, 0.0f, 0.0f}
};

const unsigned char crossing_feasible[CROSSING_N_VC][CROSSING_N_HO] = {
    {1u, 1u, 1u},
    {1u, 1u, 1u},
    {1u, 1u, 1u},
    {1u, 1u, 1u},
    {1u, 1u, 1u},
    {1u, 1u, 1u}
};

const int16_t crossing_cav_q16[CROSSING_N_VC][CROSSING_N_HO] = {
    {-32767, -32767, -32767},
    {-32767, -32767, -32767},
    {-32767, -32767, -28395},
    {-32767, -32767, -7121},
    {-32767, -32767, 18262},
    {-32767, -32767, 32767}
};

const int16_t crossing_tau_q16[CROSSING_N_VC][CROSSING_N_HO] = {
    {0, 0, 0},
    {0, 0, 0},
    {0, 0, 0},
    {0, 0, 0},
    {0, 0, 0},
    {0, 0, 0}
};

/* Cell index i (0 <= i <= n - 2) and fraction in [0, 1] of a finite x. */
static unsigned crossing_locate(const float *bp, unsigned n, float x, float *frac)
{
    unsigned lo = 0u;
    unsigned hi = n - 1u;
    if (x <= bp[0]) {
        *frac = 0.0f;
        return 0u;
    }
    if (x >= bp[n - 1u]) {
        *frac = 1.0f;
        return n - 2u;
    }
    while (hi - lo > 1u) { /* invariant: bp[lo] <= x < bp[hi] */
        unsigned mid = lo + (hi - lo) / 2u;
        if (bp[mid] <= x) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    *frac = (x - bp[lo]) / (bp[lo + 1u] - bp[lo]);
    return lo;
}

static float crossing_bilinear(const float z00, const float z01, const float z10, const float z11,
                          float u, float v)
{
    float a = z00 + (z01 - z00) * v;
    float b = z10 + (z11 - z10) * v;
    return a + (b - a) * u;
}

static float crossing_lookup_f(const float z[CROSSING_N_VC][CROSSING_N_HO], float vc, float ho)
{
    float u;
    float v;
    unsigned i = crossing_locate(crossing_vc_bp, CROSSING_N_VC, vc, &u);
    unsigned j = crossing_locate(crossing_ho_bp, CROSSING_N_HO, ho, &v);
    return crossing_bilinear(z[i][j], z[i][j + 1u], z[i + 1u][j], z[i + 1u][j + 1u], u, v);
}

static float crossing_lookup_q(const int16_t q[CROSSING_N_VC][CROSSING_N_HO], float scale, float offset,
                          float vc, float ho)
{
    float u;
    float v;
    unsigned i = crossing_locate(crossing_vc_bp, CROSSING_N_VC, vc, &u);
    unsigned j = crossing_locate(crossing_ho_bp, CROSSING_N_HO, ho, &v);
    float r = crossing_bilinear((float)q[i][j], (float)q[i][j + 1u], (float)q[i + 1u][j],
                           (float)q[i + 1u][j + 1u], u, v);
    return offset + scale * r;
}

float crossing_cav(float vc_m_s, float ho_m)
{
    if (crossing_nonfinite_f(vc_m_s) || crossing_nonfinite_f(ho_m)) {
        return CROSSING_CAV_FALLBACK;
    }
    return crossing_lookup_f(crossing_cav_table, vc_m_s, ho_m);
}

float crossing_tau(float vc_m_s, float ho_m)
{
    if (crossing_nonfinite_f(vc_m_s) || crossing_nonfinite_f(ho_m)) {
        return CROSSING_TAU_FALLBACK;
    }
    return crossing_lookup_f(crossing_tau_table, vc_m_s, ho_m);
}

float crossing_cav_fixed(float vc_m_s, float ho_m)
{
    if (crossing_nonfinite_f(vc_m_s) || crossing_nonfinite_f(ho_m)) {
        return CROSSING_CAV_FALLBACK;
    }
    return crossing_lookup_q(crossing_cav_q16, CROSSING_CAV_Q_SCALE, CROSSING_CAV_Q_OFFSET, vc_m_s, ho_m);
}

float crossing_tau_fixed(float vc_m_s, float ho_m)
{
    if (crossing_nonfinite_f(vc_m_s) || crossing_nonfinite_f(ho_m)) {
        return CROSSING_TAU_FALLBACK;
    }
    return crossing_lookup_q(crossing_tau_q16, CROSSING_TAU_Q_SCALE, CROSSING_TAU_Q_OFFSET, vc_m_s, ho_m);
}

const float crossing_vc_mid[CROSSING_N_VC - 1u] = {
    5.0f, 7.0f, 9.0f, 11.0f, 12.5f
};

const float crossing_ho_mid[CROSSING_N_HO - 1u] = {
    0.0232812501f, 0.0325937495f
};

const unsigned char crossing_policy_table[CROSSING_N_VC][CROSSING_N_HO] = {
    {0u, 0u, 0u},
    {0u, 0u, 0u},
    {0u, 0u, 0u},
    {0u, 0u, 0u},
    {0u, 0u, 0u},
    {0u, 0u, 0u}
};

/* Number of the n midpoints mid[] (increasing) that are <= a finite x: the cell of x. */
static unsigned crossing_cell(const float *mid, unsigned n, float x)
{
    unsigned lo = 0u;
    unsigned hi = n;
    while (lo < hi) { /* invariant: mid[k] <= x for k < lo, mid[k] > x for k >= hi */
        unsigned k = lo + (hi - lo) / 2u;
        if (mid[k] <= x) {
            lo = k + 1u;
        } else {
            hi = k;
        }
    }
    return lo;
}

int crossing_policy(float vc_m_s, float ho_m)
{
    if (crossing_nonfinite_f(vc_m_s) || crossing_nonfinite_f(ho_m)) {
        return CROSSING_POLICY_FALLBACK;
    }
    return (int)crossing_policy_table[crossing_cell(crossing_vc_mid, CROSSING_N_VC - 1u, vc_m_s)]
                                [crossing_cell(crossing_ho_mid, CROSSING_N_HO - 1u, ho_m)];
}
