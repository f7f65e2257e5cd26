/*
 * ap_fix.h - Q16.16 fixed-point arithmetic for the fixed build (libfixmath style).
 *
 * Number format
 *   ap_fix_t      Q16.16 in an int32_t: value = raw / 65536, range +-32767.99998,
 *                 resolution 2^-16 = 1.53e-5 (one LSB).
 *   ap_fix_acc_t  Q32.32 in an int64_t: the exact product of two Q16.16 numbers; integrators
 *                 accumulate in it so that err * dt loses nothing per tick.
 *
 * Why Q16.16 (firmware_c/README.md has the table): the largest magnitudes the controllers form
 * are a few hundred (depth error / u_min * gains ~ 320, raw thrust before saturation ~ 100 N,
 * 1/b_u = 31.4, f_q's q|q| coefficient -22.6), and the sim time runs to hours: 15 integer
 * bits cover 32767 s (9.1 h) and every intermediate with a margin of 100; the 16 fraction bits
 * give 1.5e-5 m, rad and m/s, three orders below the mission's tolerances (0.05 m, 0.5 deg,
 * 0.02 m/s). Q8.24 or Q12.20 would overflow the depth law and the clock.
 *
 * Saturation: every operation saturates to [AP_FIX_MIN, AP_FIX_MAX] = [-(2^31-1), 2^31-1]
 * through a 64-bit intermediate; the range is symmetric so negation and abs never overflow.
 * Rounding: to nearest, ties away from zero (so f(-x) = -f(x) exactly for odd operations).
 *
 * Non-finite values: fixed point has none. AP_FIX_NAN (INT32_MIN, outside the saturated range,
 * as libfixmath's fix16_overflow) is what the conversion of a non-finite value gives
 * (ap_host_from_double, the sensor decoders); arithmetic never produces it, so a controller's
 * "is finite" check becomes "is not AP_FIX_NAN". Passing AP_FIX_NAN to an arithmetic function
 * is a contract violation: the result is defined (it is treated as -32768) but meaningless.
 *
 * Shifts of negative numbers are avoided: rounding works on magnitudes (ap_fix_round_shift).
 * No libm, no floating point at run time (AP_FIX_C folds at compile time), no heap, no globals.
 */
#ifndef AP_FIX_H
#define AP_FIX_H

#include <stdbool.h>
#include <stdint.h>

typedef int32_t ap_fix_t;
typedef int64_t ap_fix_acc_t;

#define AP_FIX_FRAC_BITS 16
#define AP_FIX_ONE ((ap_fix_t)65536)
#define AP_FIX_MAX ((ap_fix_t)INT32_MAX)
#define AP_FIX_MIN ((ap_fix_t)(-INT32_MAX))
#define AP_FIX_NAN ((ap_fix_t)INT32_MIN)
#define AP_FIX_PI ((ap_fix_t)205887)     /* round(pi * 2^16) */

/* A Q16.16 constant from a floating literal, rounded to nearest (ties away from zero). Only
 * for constant expressions (the compiler folds it; no floating point at run time); the value
 * must lie in +-32767. */
#define AP_FIX_C(x) ((ap_fix_t)(((x) >= 0.0) ? (((x) * 65536.0) + 0.5) : (((x) * 65536.0) - 0.5)))

/* A Q32.32 constant from a floating literal (|x| < 2^31), rounded as AP_FIX_C. */
#define AP_FIX_ACC_C(x) \
    ((ap_fix_acc_t)(((x) >= 0.0) ? (((x) * 4294967296.0) + 0.5) : (((x) * 4294967296.0) - 0.5)))

/* Saturate a 64-bit value to [AP_FIX_MIN, AP_FIX_MAX]. */
static inline ap_fix_t ap_fix_sat(int64_t x)
{
    ap_fix_t r;
    if (x > (int64_t)AP_FIX_MAX) {
        r = AP_FIX_MAX;
    } else if (x < (int64_t)AP_FIX_MIN) {
        r = AP_FIX_MIN;
    } else {
        r = (ap_fix_t)x;
    }
    return r;
}

/* p / 2^s rounded to nearest, ties away from zero; 0 <= s <= 62, |p| < 2^63. */
static inline int64_t ap_fix_round_shift(int64_t p, uint32_t s)
{
    int64_t r = p;
    if (s > 0U) {
        const uint64_t m = (p < 0) ? ((uint64_t)0U - (uint64_t)p) : (uint64_t)p;
        const uint32_t half = s - 1U;
        const uint64_t q = (m + ((uint64_t)1U << half)) >> s;
        r = (p < 0) ? -(int64_t)q : (int64_t)q;
    }
    return r;
}

/* a + b, saturated: ap_fix_sat((int64_t)a + b) in 32-bit arithmetic (an add and two
 * conditional moves on the target instead of a 64-bit add and two 64-bit compares). On
 * overflow a and b have the sign of the true sum; INT32_MIN (AP_FIX_NAN) becomes AP_FIX_MIN. */
static inline ap_fix_t ap_fix_add(ap_fix_t a, ap_fix_t b)
{
    ap_fix_t r;
    if (__builtin_add_overflow(a, b, &r) != 0) {
        r = (a > 0) ? AP_FIX_MAX : AP_FIX_MIN;
    } else if (r == INT32_MIN) {
        r = AP_FIX_MIN;
    } else {
        /* in range */
    }
    return r;
}

/* a - b, saturated, as ap_fix_add. */
static inline ap_fix_t ap_fix_sub(ap_fix_t a, ap_fix_t b)
{
    ap_fix_t r;
    if (__builtin_sub_overflow(a, b, &r) != 0) {
        r = (a >= 0) ? AP_FIX_MAX : AP_FIX_MIN;
    } else if (r == INT32_MIN) {
        r = AP_FIX_MIN;
    } else {
        /* in range */
    }
    return r;
}

/* -a (exact: the range is symmetric). */
static inline ap_fix_t ap_fix_neg(ap_fix_t a)
{
    return ap_fix_sat(-(int64_t)a);
}

/* |a| (exact). */
static inline ap_fix_t ap_fix_abs(ap_fix_t a)
{
    return (a < 0) ? ap_fix_neg(a) : a;
}

/* a * b: the exact Q32.32 product rounded to Q16.16 (error <= 0.5 LSB), saturated. */
static inline ap_fix_t ap_fix_mul(ap_fix_t a, ap_fix_t b)
{
    return ap_fix_sat(ap_fix_round_shift((int64_t)a * (int64_t)b, 16U));
}

/* floor(n / d) for d != 0, capped at 2^31 (every quotient beyond AP_FIX_MAX saturates): the
 * 64-by-32-bit long division of Hacker's Delight (divlu, two 16-bit quotient digits) on
 * 32-bit divides, which the Cortex-M4 has in hardware (UDIV). Exact, so the same quotient as a
 * 64-bit division; on the target it replaces libgcc's __aeabi_uldivmod (a 64-by-64 routine,
 * about 60 instructions more per call) in the per-tick path. */
static inline uint32_t ap_fix_udiv_cap(uint64_t n, uint32_t d)
{
    const uint32_t cap = 0x80000000U;
    const uint32_t u1 = (uint32_t)(n >> 32U);
    const uint32_t u0 = (uint32_t)n;
    uint32_t q = cap;
    if (u1 < d) { /* else the quotient is >= 2^32 */
        const uint32_t s = (uint32_t)__builtin_clz(d);
        const uint32_t v = d << s;
        const uint32_t vn1 = v >> 16U;
        const uint32_t vn0 = v & 0xFFFFU;
        const uint32_t un32 = (s == 0U) ? u1 : ((u1 << s) | (u0 >> (32U - s)));
        const uint32_t un10 = u0 << s;
        const uint32_t un1 = un10 >> 16U;
        const uint32_t un0 = un10 & 0xFFFFU;
        uint32_t q1 = un32 / vn1;
        uint32_t rhat = un32 - (q1 * vn1);
        while ((rhat <= 0xFFFFU) && ((q1 > 0xFFFFU) || ((q1 * vn0) > ((rhat << 16U) | un1)))) {
            q1 -= 1U; /* at most twice */
            rhat += vn1;
        }
        const uint32_t un21 = ((un32 << 16U) | un1) - (q1 * v);
        uint32_t q0 = un21 / vn1;
        rhat = un21 - (q0 * vn1);
        while ((rhat <= 0xFFFFU) && ((q0 > 0xFFFFU) || ((q0 * vn0) > ((rhat << 16U) | un0)))) {
            q0 -= 1U;
            rhat += vn1;
        }
        const uint32_t quotient = (q1 << 16U) + q0;
        q = (quotient > cap) ? cap : quotient;
    }
    return q;
}

/* floor(n / d) capped at 2^31 (d != 0): a 64-bit machine (__LP64__) divides in hardware, a
 * 32-bit one (the Cortex-M4) by ap_fix_udiv_cap; the same exact quotient either way
 * (tests/test_pil.py checks ap_fix_udiv_cap against Python's integer division). */
static inline uint32_t ap_fix_udiv(uint64_t n, uint32_t d)
{
#if defined(__LP64__)
    const uint64_t q = n / d;
    return (q > 0x80000000U) ? 0x80000000U : (uint32_t)q;
#else
    return ap_fix_udiv_cap(n, d);
#endif
}

/* a / b rounded to nearest (error <= 0.5 LSB), saturated. Division by zero saturates with the
 * sign of a: +-AP_FIX_MAX, and 0 for 0 / 0 (documented, never a trap). */
static inline ap_fix_t ap_fix_div(ap_fix_t a, ap_fix_t b)
{
    ap_fix_t r;
    const uint64_t ub = (b < 0) ? ((uint64_t)0U - (uint64_t)(int64_t)b) : (uint64_t)b;
    if (ub == 0U) {
        r = (a > 0) ? AP_FIX_MAX : ((a < 0) ? AP_FIX_MIN : 0);
    } else {
        const int64_t n = (int64_t)a * (int64_t)AP_FIX_ONE;
        const uint64_t un = (n < 0) ? ((uint64_t)0U - (uint64_t)n) : (uint64_t)n;
        const uint64_t uq = ap_fix_udiv(un + (ub >> 1U), (uint32_t)ub);
        const bool negative = (n < 0) != (b < 0);
        r = ap_fix_sat(negative ? -(int64_t)uq : (int64_t)uq);
    }
    return r;
}

/* acc + a * b in Q32.32, exact unless the sum leaves +-(2^63 - 1), where it saturates. */
static inline ap_fix_acc_t ap_fix_acc_mac(ap_fix_acc_t acc, ap_fix_t a, ap_fix_t b)
{
    const int64_t p = (int64_t)a * (int64_t)b;
    ap_fix_acc_t r;
    if ((p > 0) && (acc > (INT64_MAX - p))) {
        r = INT64_MAX;
    } else if ((p < 0) && (acc < (-INT64_MAX - p))) {
        r = -INT64_MAX;
    } else {
        r = acc + p;
    }
    return r;
}

/* a + b in Q32.32, saturating at +-(2^63 - 1); a, b in that range. */
static inline ap_fix_acc_t ap_fix_acc_add(ap_fix_acc_t a, ap_fix_acc_t b)
{
    ap_fix_acc_t r;
    if ((b > 0) && (a > (INT64_MAX - b))) {
        r = INT64_MAX;
    } else if ((b < 0) && (a < (-INT64_MAX - b))) {
        r = -INT64_MAX;
    } else {
        r = a + b;
    }
    return r;
}

/* a (Q32.32) / b (Q16.16) to Q16.16, rounded to nearest, saturated; b = 0 as ap_fix_div. */
static inline ap_fix_t ap_fix_acc_div(ap_fix_acc_t a, ap_fix_t b)
{
    ap_fix_t r;
    const uint64_t ub = (b < 0) ? ((uint64_t)0U - (uint64_t)(int64_t)b) : (uint64_t)b;
    if (ub == 0U) {
        r = (a > 0) ? AP_FIX_MAX : ((a < 0) ? AP_FIX_MIN : 0);
    } else {
        const uint64_t ua = (a < 0) ? ((uint64_t)0U - (uint64_t)a) : (uint64_t)a;
        const uint64_t uq = ap_fix_udiv(ua + (ub >> 1U), (uint32_t)ub);
        const bool negative = (a < 0) != (b < 0);
        r = (uq > (uint64_t)AP_FIX_MAX) ? (negative ? AP_FIX_MIN : AP_FIX_MAX)
                                         : (negative ? -(ap_fix_t)uq : (ap_fix_t)uq);
    }
    return r;
}

/* A Q32.32 accumulator rounded to Q16.16 (error <= 0.5 LSB), saturated. */
static inline ap_fix_t ap_fix_acc_value(ap_fix_acc_t acc)
{
    return ap_fix_sat(ap_fix_round_shift(acc, 16U));
}

/* sin(x), x in rad over the whole Q16.16 range. Range reduction by pi/2 in Q16.44, then
 * degree-9/10 Taylor polynomials in Q2.30 on |r| <= pi/4. Error against the exact sine of
 * the represented x: <= 0.5 LSB (final rounding) + 1e-8 (polynomial and Q30 arithmetic);
 * tested exhaustively on +-8 pi and sampled on the whole range (<= 0.51 LSB). */
ap_fix_t ap_fix_sin(ap_fix_t x);

/* cos(x): as ap_fix_sin, one quadrant on. Same bound. */
ap_fix_t ap_fix_cos(ap_fix_t x);

/* tanh(x) over the whole range: (1 - e)/(1 + e) with e = exp(-2|x|) = 2^-(2|x| log2 e) by a
 * degree-9 polynomial in Q30; +-1 exactly for |x| >= 6.5 (where 1 - tanh < 0.5 LSB). Error
 * <= 0.5 LSB + 1e-7; tested exhaustively on +-8 and sampled beyond (<= 0.51 LSB). */
ap_fix_t ap_fix_tanh(ap_fix_t x);

#endif /* AP_FIX_H */
