/* crossing_table_int.c: data and integer-only lookups of crossing_table_int.h. */
#include "crossing_table_int.h"

const int32_t crossing_int_vc_bp[CROSSING_INT_N_VC] = {
    INT32_C(268435456), INT32_C(402653184), INT32_C(536870912), INT32_C(671088640), INT32_C(805306368), INT32_C(872415232)
};

const int32_t crossing_int_ho_bp[CROSSING_INT_N_HO] = {
    INT32_C(19998441), INT32_C(29997662), INT32_C(39996883)
};

const int32_t crossing_int_vc_mid[CROSSING_INT_N_VC - 1u] = {
    INT32_C(335544320), INT32_C(469762048), INT32_C(603979776), INT32_C(738197504), INT32_C(838860800)
};

const int32_t crossing_int_ho_mid[CROSSING_INT_N_HO - 1u] = {
    INT32_C(24998052), INT32_C(34997273)
};

const int16_t crossing_int_cav[CROSSING_INT_N_VC][CROSSING_INT_N_HO] = {
    {-32767, -32767, -32767},
    {-32767, -32767, -32767},
    {-32767, -32767, -28395},
    {-32767, -32767, -7121},
    {-32767, -32767, 18262},
    {-32767, -32767, 32767}
};

const int16_t crossing_int_tau[CROSSING_INT_N_VC][CROSSING_INT_N_HO] = {
    {0, 0, 0},
    {0, 0, 0},
    {0, 0, 0},
    {0, 0, 0},
    {0, 0, 0},
    {0, 0, 0}
};

const uint8_t crossing_int_policy[CROSSING_INT_N_VC][CROSSING_INT_N_HO] = {
    {0u, 0u, 0u},
    {0u, 0u, 0u},
    {0u, 0u, 0u},
    {0u, 0u, 0u},
    {0u, 0u, 0u},
    {0u, 0u, 0u}
};

/* Cell index i (0 <= i <= n - 2) of x, its offset dx = x - bp[i] and width. */
static uint32_t crossing_int_locate(const int32_t *bp, uint32_t n, int32_t x, uint32_t *dx,
                               uint32_t *w)
{
    uint32_t lo = 0u;
    uint32_t hi = n - 1u;
    if (x <= bp[0]) {
        *dx = 0u;
        *w = 1u;
        return 0u;
    }
    if (x >= bp[n - 1u]) {
        *dx = 1u;
        *w = 1u;
        return n - 2u;
    }
    while (hi - lo > 1u) { /* invariant: bp[lo] <= x < bp[hi] */
        uint32_t mid = lo + (hi - lo) / 2u;
        if (bp[mid] <= x) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    /* |bp| < 2^30, so both differences fit */
    *dx = (uint32_t)(x - bp[lo]);
    *w = (uint32_t)(bp[lo + 1u] - bp[lo]);
    return lo;
}

/* Q15 fraction floor(dx 2^15 / w) (0 <= dx <= w, 1 <= w < 2^31): restoring
 * binary long division in 32 bits, the same 16 steps for every input (no
 * 64-bit division routine, no data-dependent loop count). */
static uint32_t crossing_int_frac(uint32_t dx, uint32_t w)
{
    uint32_t ge = (uint32_t)(dx >= w);
    uint32_t q = ge;
    uint32_t rem = dx - (w & (0u - ge)); /* rem < w */
    uint32_t k;
    for (k = 0u; k < 15u; ++k) {
        rem <<= 1; /* rem < 2 w < 2^32 */
        ge = (uint32_t)(rem >= w);
        q = (q << 1) | ge;
        rem -= w & (0u - ge);
    }
    return q;
}

/* The int16 code floor((a (2^15 - u) + b u + 2^29) / 2^30) - 32768 of the
 * blend of a, b <= 65535 2^15 at u <= 2^15, in 32-bit integers: with a =
 * 2^15 ah + al and b = 2^15 bh + bl (al, bl < 2^15), the blend is 2^15 hi +
 * lo, hi = ah (2^15 - u) + bh u < 2^31 and lo = al (2^15 - u) + bl u < 2^30,
 * and the code is floor((hi + floor((lo + 2^29) / 2^15)) / 2^15) - 32768. */
static int16_t crossing_int_round(uint32_t a, uint32_t b, uint32_t u)
{
    uint32_t hi = (a >> 15) * (32768u - u) + (b >> 15) * u;
    uint32_t lo = (a & 32767u) * (32768u - u) + (b & 32767u) * u;
    uint32_t s = hi + ((lo + (UINT32_C(1) << 29)) >> 15); /* < 2^31 + 2^16 */
    return (int16_t)((int32_t)(s >> 15) - 32768);
}

static int16_t crossing_int_bilinear(const int16_t z[CROSSING_INT_N_VC][CROSSING_INT_N_HO], int32_t vc_q,
                                int32_t ho_q)
{
    uint32_t dx;
    uint32_t w;
    uint32_t i = crossing_int_locate(crossing_int_vc_bp, CROSSING_INT_N_VC, vc_q, &dx, &w);
    uint32_t u = crossing_int_frac(dx, w);
    uint32_t j = crossing_int_locate(crossing_int_ho_bp, CROSSING_INT_N_HO, ho_q, &dx, &w);
    uint32_t v = crossing_int_frac(dx, w);
    /* codes biased to 1..65535: every product below is unsigned and exact */
    uint32_t c00 = (uint32_t)((int32_t)z[i][j] + 32768);
    uint32_t c01 = (uint32_t)((int32_t)z[i][j + 1u] + 32768);
    uint32_t c10 = (uint32_t)((int32_t)z[i + 1u][j] + 32768);
    uint32_t c11 = (uint32_t)((int32_t)z[i + 1u][j + 1u] + 32768);
    uint32_t a = c00 * (32768u - v) + c01 * v; /* < 2^31 */
    uint32_t b = c10 * (32768u - v) + c11 * v;
    return crossing_int_round(a, b, u);
}

int16_t crossing_cav_int(int32_t vc_q, int32_t ho_q)
{
    return crossing_int_bilinear(crossing_int_cav, vc_q, ho_q);
}

int16_t crossing_tau_int(int32_t vc_q, int32_t ho_q)
{
    return crossing_int_bilinear(crossing_int_tau, vc_q, ho_q);
}

/* Number of the n midpoints mid[] (increasing) that are <= x: the cell of x. */
static uint32_t crossing_int_cell(const int32_t *mid, uint32_t n, int32_t x)
{
    uint32_t lo = 0u;
    uint32_t hi = n;
    while (lo < hi) { /* invariant: mid[k] <= x for k < lo, mid[k] > x for k >= hi */
        uint32_t k = lo + (hi - lo) / 2u;
        if (mid[k] <= x) {
            lo = k + 1u;
        } else {
            hi = k;
        }
    }
    return lo;
}

int crossing_policy_int(int32_t vc_q, int32_t ho_q)
{
    return (int)crossing_int_policy[crossing_int_cell(crossing_int_vc_mid, CROSSING_INT_N_VC - 1u, vc_q)]
                              [crossing_int_cell(crossing_int_ho_mid, CROSSING_INT_N_HO - 1u, ho_q)];
}
