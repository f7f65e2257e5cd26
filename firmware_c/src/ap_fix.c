/*
 * ap_fix.c - Q16.16 transcendental functions: sin, cos, tanh, floored modulo.
 *
 * Internal format Q2.30 in int64_t (1.0 = 2^30); products of two Q30 numbers stay below 2^62.
 * Polynomial coefficients are the Taylor coefficients rounded to Q30 (values in comments).
 * Error budget per function: see ap_fix.h; tests/test_fix.c checks it exhaustively.
 */
#include "ap_fix.h"

#define Q30_ONE ((int64_t)1073741824)      /* 2^30 */
#define Q28_SCALE ((int64_t)268435456)     /* 2^28 */
#define Q46_ONE ((int64_t)70368744177664)  /* 2^46 */

/* range reduction */
#define TWO_OVER_PI_Q30 ((int64_t)683565276)   /* 2/pi */
#define PIO2_Q44 ((int64_t)27633741218861)     /* pi/2 in Q16.44 */

/* sin r = r (1 + r^2 (S3 + r^2 (S5 + r^2 (S7 + r^2 S9)))) */
#define S3 ((int64_t)-178956971) /* -1/3! */
#define S5 ((int64_t)8947849)    /*  1/5! */
#define S7 ((int64_t)-213044)    /* -1/7! */
#define S9 ((int64_t)2959)       /*  1/9! */
/* cos r = 1 + r^2 (C2 + r^2 (C4 + r^2 (C6 + r^2 (C8 + r^2 C10)))) */
#define C2 ((int64_t)-536870912) /* -1/2! */
#define C4 ((int64_t)44739243)   /*  1/4! */
#define C6 ((int64_t)-1491308)   /* -1/6! */
#define C8 ((int64_t)26631)      /*  1/8! */
#define C10 ((int64_t)-296)      /* -1/10! */

/* exp */
#define LOG2E_Q30 ((int64_t)1549082005) /* log2(e) */
#define LN2_Q30 ((int64_t)744261118)    /* ln(2) */
#define TANH_ONE_FROM ((ap_fix_t)425984) /* 6.5: 1 - tanh(6.5) = 4.5e-6 < 0.5 LSB */

/* a b in Q30, rounded; both |a|, |b| < 2^31 (every caller: Q30 values of magnitude <= 1
 * and the coefficients), so the product is one 32 x 32 -> 64-bit multiply (SMULL on the
 * target instead of a 64 x 64 one): the same value */
static int64_t q30_mul(int64_t a, int64_t b)
{
    return ap_fix_round_shift((int64_t)(int32_t)a * (int64_t)(int32_t)b, 30U);
}

/* sin and cos of r (Q30, |r| <= 0.8) in Q30 */
static int64_t sin_q30(int64_t r)
{
    const int64_t r2 = q30_mul(r, r);
    int64_t p = S9;
    p = S7 + q30_mul(r2, p);
    p = S5 + q30_mul(r2, p);
    p = S3 + q30_mul(r2, p);
    p = Q30_ONE + q30_mul(r2, p);
    return q30_mul(r, p);
}

static int64_t cos_q30(int64_t r)
{
    const int64_t r2 = q30_mul(r, r);
    int64_t p = C10;
    p = C8 + q30_mul(r2, p);
    p = C6 + q30_mul(r2, p);
    p = C4 + q30_mul(r2, p);
    p = C2 + q30_mul(r2, p);
    return Q30_ONE + q30_mul(r2, p);
}

/* sin(x + quarter_turns * pi/2) */
static ap_fix_t sin_quadrant(ap_fix_t x, int64_t quarter_turns)
{
    /* k = nearest integer to x / (pi/2); |k| <= 20861 */
    const int64_t k = ap_fix_round_shift((int64_t)x * TWO_OVER_PI_Q30, 46U);
    /* r = x - k pi/2 in Q16.44 (|x| 2^28 < 2^59, |k| PIO2_Q44 < 2^60), then Q30 */
    const int64_t r44 = ((int64_t)x * Q28_SCALE) - (k * PIO2_Q44);
    const int64_t r = ap_fix_round_shift(r44, 14U);
    const int64_t quadrant = (((k + quarter_turns) % 4) + 4) % 4;
    int64_t v;
    switch (quadrant) {
    case 0:
        v = sin_q30(r);
        break;
    case 1:
        v = cos_q30(r);
        break;
    case 2:
        v = -sin_q30(r);
        break;
    default:
        v = -cos_q30(r);
        break;
    }
    return ap_fix_sat(ap_fix_round_shift(v, 14U));
}

ap_fix_t ap_fix_sin(ap_fix_t x)
{
    return sin_quadrant(x, 0);
}

ap_fix_t ap_fix_cos(ap_fix_t x)
{
    return sin_quadrant(x, 1);
}

/* exp(-y) in Q30 for 0 <= y < 13 (y in Q16.16) */
static int64_t exp_neg_q30(ap_fix_t y)
{
    /* y log2(e) = n + f, n integer, 0 <= f < 1; exp(-y) = 2^-n e^(-f ln 2) */
    const int64_t z = (int64_t)y * LOG2E_Q30;           /* Q46, < 2^51 */
    const int64_t n = z / Q46_ONE;                      /* z >= 0: floor */
    const int64_t f46 = z - (n * Q46_ONE);
    const int64_t t = -q30_mul(ap_fix_round_shift(f46, 16U), LN2_Q30); /* -f ln 2 */
    /* e^t = 1 + t (1 + t (1/2! + t (1/3! + ... t (1/9!)))) */
    int64_t p = (int64_t)2959;                /* 1/9! */
    p = (int64_t)26631 + q30_mul(t, p);       /* 1/8! */
    p = (int64_t)213044 + q30_mul(t, p);      /* 1/7! */
    p = (int64_t)1491308 + q30_mul(t, p);     /* 1/6! */
    p = (int64_t)8947849 + q30_mul(t, p);     /* 1/5! */
    p = (int64_t)44739243 + q30_mul(t, p);    /* 1/4! */
    p = (int64_t)178956971 + q30_mul(t, p);   /* 1/3! */
    p = (int64_t)536870912 + q30_mul(t, p);   /* 1/2! */
    p = Q30_ONE + q30_mul(t, p);
    p = Q30_ONE + q30_mul(t, p);
    return ap_fix_round_shift(p, (uint32_t)n); /* n <= 18 */
}

ap_fix_t ap_fix_tanh(ap_fix_t x)
{
    const ap_fix_t ax = ap_fix_abs(x);
    ap_fix_t r;
    if (ax >= TANH_ONE_FROM) {
        r = AP_FIX_ONE;
    } else {
        const int64_t e = exp_neg_q30(ax + ax);  /* ax < 6.5: no overflow */
        const int64_t num = Q30_ONE - e;
        const int64_t den = Q30_ONE + e;
        /* num >= 0, den in (2^30, 2^31]: the quotient (<= 2^16) by the 64-by-32 division of
         * ap_fix_udiv (UDIV on the target), the same floor as the 64-bit division it replaces
         * (libgcc's __aeabi_ldivmod, the last 64-bit division in the per-tick path) */
        const int64_t scaled = (num * (int64_t)AP_FIX_ONE) + (den / 2);
        r = (ap_fix_t)ap_fix_udiv((uint64_t)scaled, (uint32_t)den);
    }
    return (x < 0) ? -r : r;
}
