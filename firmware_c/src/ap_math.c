/*
 * ap_math.c - deterministic sin, cos, tanh and fmod (ap_math.h), written once for the double
 * and the float build. The double build mirrors autopilot/controllers/detmath.py operation by
 * operation (the same expressions in the same order; -ffp-contract=off keeps a * b + c two
 * roundings), so the two give the same bits; read one against the other.
 *
 * The algorithms and the double constants are fdlibm's: "Copyright (C) 1993 by Sun
 * Microsystems, Inc. All rights reserved. Developed at SunPro, a Sun Microsystems, Inc.
 * business. Permission to use, copy, modify, and distribute this software is freely granted,
 * provided that this notice is preserved." The float constants are the double ones rounded
 * to float, and pi/2 and ln 2 cut into float-sized parts the same way.
 */
#include "ap_math.h"

#if defined(AP_SCALAR_DOUBLE) || defined(AP_SCALAR_FLOAT)

#include <stdbool.h>
#include <stdint.h>

#if defined(AP_SCALAR_DOUBLE)
typedef uint64_t ap_mant_t; /* a significand as an integer */
#define K_MANT_BITS 53
#define K_MANT_TOP 0x1p53             /* 2^53: significands lie in [2^52, 2^53) */
#define K_MANT_LOW 0x1p52
#define K_SPLIT 134217729.0           /* 2^27 + 1, Veltkamp's split */
#define K_MAX 0x1.fffffffffffffp+1023 /* the largest finite double */
#define K_POW_STEPS 10U                /* 2^(2^j) for j < 10: exponents up to 1023 */
#define K_POW_UP {0x1p1, 0x1p2, 0x1p4, 0x1p8, 0x1p16, 0x1p32, 0x1p64, 0x1p128, 0x1p256, 0x1p512}
#define K_POW_DOWN                                                                              \
    {0x1p-1, 0x1p-2, 0x1p-4, 0x1p-8, 0x1p-16, 0x1p-32, 0x1p-64, 0x1p-128, 0x1p-256, 0x1p-512}
#define K_SMALL 0x1p-900
/* fdlibm k_sin.c, k_cos.c */
#define K_S1 (-0x1.5555555555549p-3)
#define K_S2 0x1.111111110f8a6p-7
#define K_S3 (-0x1.a01a019c161d5p-13)
#define K_S4 0x1.71de357b1fe7dp-19
#define K_S5 (-0x1.ae5e68a2b9cebp-26)
#define K_S6 0x1.5d93a5acfd57cp-33
#define K_C1 0x1.555555555554cp-5
#define K_C2 (-0x1.6c16c16c15177p-10)
#define K_C3 0x1.a01a019cb1590p-16
#define K_C4 (-0x1.27e4f809c52adp-22)
#define K_C5 0x1.1ee9ebdb4b1c4p-29
#define K_C6 (-0x1.8fae9be8838d4p-37)
/* reduction: pi/2 in three 33-bit parts and a tail; beyond K_MEDIUM_LIMIT n * part is inexact */
#define K_PIO4_LIMIT 0x1.921fcp-1
#define K_MEDIUM_LIMIT 0x1.921fcp+20
#define K_INVPIO2 0x1.45f306dc9c883p-1
#define K_PIO2_1 0x1.921fb544p+0
#define K_PIO2_2 0x1.0b4611a6p-34
#define K_PIO2_3 0x1.3198a2ep-69
#define K_PIO2_3T 0x1.b839a252049c1p-104
#define K_PIO2_HI 0x1.921fb54442d18p+0
#define K_PIO2_LO 0x1.1a62633145c07p-54
/* fdlibm s_expm1.c */
#define K_LN2_HI 0x1.62e42feep-1
#define K_LN2_LO 0x1.a39ef35793c76p-33
#define K_INVLN2 0x1.71547652b82fep+0
#define K_Q1 (-0x1.11111111110f4p-5)
#define K_Q2 0x1.a01a019fe5585p-10
#define K_Q3 (-0x1.4ce199eaadbb7p-14)
#define K_Q4 0x1.0cfca86e65239p-18
#define K_Q5 (-0x1.afdb76e09c32dp-23)
#define K_HALF_LN2 0x1.62e43p-2
#define K_ONE_HALF_LN2 0x1.0a2b2p+0
#define K_TINY_EXPM1 0x1p-54
#define K_TINY_TANH 0x1p-28
#define K_TINY 0x1p-27
#define K_TWO32 0x1p32
#define K_TWO_M32 0x1p-32
#define K_ONE 1.0
#define K_TWO 2.0
#define K_THREE 3.0
#define K_SIX 6.0
#define K_HALF 0.5
#define K_QUARTER 0.25
#define K_EIGHTH 0.125
#define K_ZERO 0.0
#define K_TANH_ONE 22.0
#else
typedef uint32_t ap_mant_t;
#define K_MANT_BITS 24
#define K_MANT_TOP 0x1p24F
#define K_MANT_LOW 0x1p23F
#define K_SPLIT 4097.0F /* 2^12 + 1 */
#define K_MAX 0x1.fffffep+127F
#define K_POW_STEPS 7U /* 2^(2^j) for j < 7: exponents up to 127 */
#define K_POW_UP {0x1p1F, 0x1p2F, 0x1p4F, 0x1p8F, 0x1p16F, 0x1p32F, 0x1p64F}
#define K_POW_DOWN {0x1p-1F, 0x1p-2F, 0x1p-4F, 0x1p-8F, 0x1p-16F, 0x1p-32F, 0x1p-64F}
#define K_SMALL 0x1p-90F
#define K_S1 (-0x1.555556p-3F)
#define K_S2 0x1.111112p-7F
#define K_S3 (-0x1.a01a02p-13F)
#define K_S4 0x1.71de36p-19F
#define K_S5 (-0x1.ae5e68p-26F)
#define K_S6 0x1.5d93a6p-33F
#define K_C1 0x1.555556p-5F
#define K_C2 (-0x1.6c16c2p-10F)
#define K_C3 0x1.a01a02p-16F
#define K_C4 (-0x1.27e4f8p-22F)
#define K_C5 0x1.1ee9ecp-29F
#define K_C6 (-0x1.8fae9cp-37F)
/* pi/2 in three 17-bit parts: n * part exact for n <= 2^7 */
#define K_PIO4_LIMIT 0x1.921fcp-1F
#define K_MEDIUM_LIMIT 0x1.921fp+7F
#define K_INVPIO2 0x1.45f306p-1F
#define K_PIO2_1 0x1.921fp+0F
#define K_PIO2_2 0x1.6a88p-17F
#define K_PIO2_3 0x1.0b46p-34F
#define K_PIO2_3T 0x1.1a6264p-54F
#define K_PIO2_HI 0x1.921fb6p+0F
#define K_PIO2_LO (-0x1.777a5cp-25F)
/* ln 2 in 16 bits: k * K_LN2_HI exact for |k| < 2^8 */
#define K_LN2_HI 0x1.62e4p-1F
#define K_LN2_LO 0x1.7f7d1cp-20F
#define K_INVLN2 0x1.715476p+0F
#define K_Q1 (-0x1.111112p-5F)
#define K_Q2 0x1.a01a02p-10F
#define K_Q3 (-0x1.4ce19ap-14F)
#define K_Q4 0x1.0cfca8p-18F
#define K_Q5 (-0x1.afdb76p-23F)
#define K_HALF_LN2 0x1.62e43p-2F
#define K_ONE_HALF_LN2 0x1.0a2b2p+0F
#define K_TINY_EXPM1 0x1p-54F
#define K_TINY_TANH 0x1p-28F
#define K_TINY 0x1p-27F
#define K_TWO32 0x1p32F
#define K_TWO_M32 0x1p-32F
#define K_ONE 1.0F
#define K_TWO 2.0F
#define K_THREE 3.0F
#define K_SIX 6.0F
#define K_HALF 0.5F
#define K_QUARTER 0.25F
#define K_EIGHTH 0.125F
#define K_ZERO 0.0F
/* tanh(x) rounds to +-1 from 9.0109 on (every float of [9.25, 22) gives +-1 through expm1:
 * tests/test_math_fma.c), so the float build stops there; the double's is fdlibm's 22 */
#if defined(AP_MATH_TANH_ONE)
#define K_TANH_ONE AP_MATH_TANH_ONE
#else
#define K_TANH_ONE 9.25F
#endif
#endif

/* AP_MATH_FMA (0 or 1): two_prod_err by the FPU's fused multiply-add; by default in the float
 * build where it is an instruction (the Cortex-M4F's VFMA/VFNMS.F32), 32 fewer per tanh */
#if !defined(AP_MATH_FMA)
#if defined(AP_SCALAR_FLOAT) && defined(__ARM_FEATURE_FMA)
#define AP_MATH_FMA 1
#else
#define AP_MATH_FMA 0
#endif
#endif
#if AP_MATH_FMA && !defined(AP_SCALAR_FLOAT)
#error "AP_MATH_FMA is for the float build (one fmaf, ap_real_t float)"
#endif

#define WINDOW_WORDS 6U /* 192 bits of 2/pi per reduction (detmath.WINDOW) */
#define TWO_OVER_PI_WORDS 39U

static ap_real_t abs_real(ap_real_t x)
{
    return (x < K_ZERO) ? -x : x;
}

/* y 2^k, exactly where the result is representable (steps of 2^32, then one power of two) */
static ap_real_t scale2(ap_real_t y, int32_t k)
{
    ap_real_t r = y;
    int32_t j = k;
    while (j >= 32) {
        r = r * K_TWO32;
        j -= 32;
    }
    while (j <= -32) {
        r = r * K_TWO_M32;
        j += 32;
    }
    if (j >= 0) {
        const uint32_t bit = (uint32_t)1U << (uint32_t)j;
        const ap_real_t p = (ap_real_t)bit;
        r = r * p;
    } else {
        const int32_t nj = -j;
        const uint32_t bit = (uint32_t)1U << (uint32_t)nj;
        const ap_real_t p = (ap_real_t)bit;
        r = r / p;
    }
    return r;
}

/* a b - p exactly, for p the rounded a b (Dekker's product with Veltkamp's split); with
 * AP_MATH_FMA one fused multiply-add: exact as well (no callers' a b is near underflow or
 * overflow), so the same bits (tests/test_math_fma.c compares the two) */
static ap_real_t two_prod_err(ap_real_t a, ap_real_t b, ap_real_t p)
{
#if AP_MATH_FMA
    return __builtin_fmaf(a, b, -p);
#else
    const ap_real_t ca = K_SPLIT * a;
    const ap_real_t a_hi = ca - (ca - a);
    const ap_real_t a_lo = a - a_hi;
    const ap_real_t cb = K_SPLIT * b;
    const ap_real_t b_hi = cb - (cb - b);
    const ap_real_t b_lo = b - b_hi;
    return ((((a_hi * b_hi) - p) + (a_hi * b_lo)) + (a_lo * b_hi)) + (a_lo * b_lo);
#endif
}

/* ax = m 2^q with 2^(K_MANT_BITS - 1) <= m < 2^K_MANT_BITS, for finite ax > 0 (exact): the
 * binary digits of q's magnitude, largest first, each a scaling by 2^(2^j) */
static ap_mant_t significand(ap_real_t ax, int32_t *q)
{
    static const ap_real_t pow_up[K_POW_STEPS] = K_POW_UP;
    static const ap_real_t pow_down[K_POW_STEPS] = K_POW_DOWN;
    ap_real_t y = ax;
    int32_t e = 0;
    uint32_t i;
    if (y < K_SMALL) { /* subnormal or nearly: bring q within the steps' reach */
        const uint32_t top_step = (uint32_t)1U << (K_POW_STEPS - 1U);
        y = y * pow_up[K_POW_STEPS - 1U];
        e = -(int32_t)top_step;
    }
    for (i = K_POW_STEPS; i > 0U; i--) {
        const uint32_t j = i - 1U;
        const uint32_t step = (uint32_t)1U << j;
        if (y >= (K_MANT_LOW * pow_up[j])) {
            y = y * pow_down[j];
            e += (int32_t)step;
        } else if (y < (K_MANT_TOP * pow_down[j])) {
            y = y * pow_up[j];
            e -= (int32_t)step;
        } else {
            /* this power of two is not in q */
        }
    }
    *q = e;
    return (ap_mant_t)y;
}

/* --- sin and cos ------------------------------------------------------------------------- */

/* sin(x + y) for |x + y| <= ~pi/4, |y| <= ulp(x) / 2 */
static ap_real_t ksin(ap_real_t x, ap_real_t y)
{
    const ap_real_t z = x * x;
    const ap_real_t w = z * z;
    const ap_real_t r = (K_S2 + (z * (K_S3 + (z * K_S4)))) + ((z * w) * (K_S5 + (z * K_S6)));
    const ap_real_t v = z * x;
    return x - (((z * ((K_HALF * y) - (v * r))) - y) - (v * K_S1));
}

/* cos(x + y) for |x + y| <= ~pi/4 */
static ap_real_t kcos(ap_real_t x, ap_real_t y)
{
    const ap_real_t z = x * x;
    const ap_real_t w = z * z;
    const ap_real_t r = (z * (K_C1 + (z * (K_C2 + (z * K_C3))))) +
                        ((w * w) * (K_C4 + (z * (K_C5 + (z * K_C6)))));
    const ap_real_t hz = K_HALF * z;
    const ap_real_t w2 = K_ONE - hz;
    return w2 + (((K_ONE - w2) - hz) + ((z * r) - (x * y)));
}

/* n mod 4 with ax - n pi/2 = y0 + y1, for pi/4 <~ ax < K_MEDIUM_LIMIT (Cody-Waite, both
 * subtractions' rounding errors kept by two-sums) */
static uint32_t rem_pio2_medium(ap_real_t ax, ap_real_t *y0, ap_real_t *y1)
{
    const ap_real_t tn = (ax * K_INVPIO2) + K_HALF;
    const int32_t n = (int32_t)tn;
    const ap_real_t fn = (ap_real_t)n;
    const ap_real_t r = ax - (fn * K_PIO2_1); /* exact */
    ap_real_t w = fn * K_PIO2_2;
    const ap_real_t s = r - w;
    ap_real_t bb = s - r;
    ap_real_t e = (r - (s - bb)) + ((-w) - bb);
    w = fn * K_PIO2_3;
    const ap_real_t s2 = s - w;
    bb = s2 - s;
    e = e + ((s - (s2 - bb)) + ((-w) - bb));
    const ap_real_t tail = e - (fn * K_PIO2_3T);
    const ap_real_t h = s2 + tail;
    *y0 = h;
    *y1 = (s2 - h) + tail;
    return (uint32_t)n & 3U;
}

/* The integer part of the large reduction: for ax = m 2^q, the low 192 bits of
 * m * (192 bits of 2/pi from fraction bit q - 1): 2 bits of n, 190 of a fraction f folded to
 * [-1/2, 1/2) (*neg for the negative half). Returns n mod 4; *g the top 64 bits of |f| (its
 * leading 1 at bit 63) and *length the bit length of |f| (0 when f = 0). */
static uint32_t rem_pio2_bits(ap_mant_t m, int32_t q, bool *neg, uint64_t *g, uint32_t *length)
{
    /* the first 1184 bits of the binary fraction of 2/pi, after two zero words (bit i of the
     * fraction, counted from 1, is bit i + 63 counted from the top of word 0) */
    static const uint32_t two_over_pi[TWO_OVER_PI_WORDS] = {
        0x00000000U, 0x00000000U,
        0xA2F9836EU, 0x4E441529U, 0xFC2757D1U, 0xF534DDC0U, 0xDB629599U, 0x3C439041U,
        0xFE5163ABU, 0xDEBBC561U, 0xB7246E3AU, 0x424DD2E0U, 0x06492EEAU, 0x09D1921CU,
        0xFE1DEB1CU, 0xB129A73EU, 0xE88235F5U, 0x2EBB4484U, 0xE99C7026U, 0xB45F7E41U,
        0x3991D639U, 0x835339F4U, 0x9C845F8BU, 0xBDF9283BU, 0x1FF897FFU, 0xDE05980FU,
        0xEF2F118BU, 0x5A0A6D1FU, 0x6D367ECFU, 0x27CB09B7U, 0x4F463F66U, 0x9E5FEA2DU,
        0x7527BAC7U, 0xEBE5F17BU, 0x3D0739F7U, 0x8A5292EAU, 0x6BFB5FB1U, 0x1F8D5D08U,
        0x56033046U};
    const int32_t start_bit = q + 62; /* >= 0: q >= -62 in both builds' large range */
    const uint32_t start = (uint32_t)start_bit;
    const uint32_t word = start >> 5U;
    const uint32_t shift = start & 31U;
    uint32_t t[WINDOW_WORDS];
    uint32_t p[WINDOW_WORDS + 2U] = {0U, 0U, 0U, 0U, 0U, 0U, 0U, 0U}; /* f 2^64: 2 zero words */
    uint32_t i;
    for (i = 0U; i < WINDOW_WORDS; i++) {
        const uint32_t hi = two_over_pi[word + (WINDOW_WORDS - 1U) - i];
        const uint32_t lo = two_over_pi[word + WINDOW_WORDS - i];
        t[i] = (shift == 0U) ? hi : ((hi << shift) | (lo >> (32U - shift)));
    }
    const uint64_t mm = (uint64_t)m;
    const uint32_t ml[2] = {(uint32_t)(mm & 0xFFFFFFFFU), (uint32_t)(mm >> 32U)};
    for (i = 0U; i < 2U; i++) {
        uint64_t carry = 0U;
        uint32_t j;
        for (j = 0U; (i + j) < WINDOW_WORDS; j++) {
            const uint64_t acc = ((uint64_t)ml[i] * (uint64_t)t[j]) + (uint64_t)p[2U + i + j] +
                                 carry;
            p[2U + i + j] = (uint32_t)(acc & 0xFFFFFFFFU);
            carry = acc >> 32U;
        }
    }
    uint32_t n = p[7] >> 30U;
    p[7] &= 0x3FFFFFFFU;
    *neg = (p[7] & 0x20000000U) != 0U;
    if (*neg) { /* f = 2^190 - f */
        uint32_t carry = 1U; /* ~f + 1 */
        n += 1U;
        for (i = 2U; i < (WINDOW_WORDS + 2U); i++) {
            const uint32_t v = ~p[i];
            p[i] = v + carry;
            if (p[i] != 0U) {
                carry = 0U;
            }
        }
        p[7] &= 0x3FFFFFFFU;
    }
    uint32_t len = 0U;
    i = WINDOW_WORDS + 2U;
    while ((len == 0U) && (i > 2U)) { /* the highest nonzero word and its highest bit */
        i--;
        uint32_t v = p[i];
        uint32_t bits = 0U;
        while (v != 0U) {
            v >>= 1U;
            bits++;
        }
        if (bits != 0U) {
            len = (32U * (i - 2U)) + bits;
        }
    }
    *length = len;
    *g = 0U;
    if (len != 0U) { /* bits len .. len + 63 of f 2^64 */
        const uint32_t k = len >> 5U;
        const uint32_t s = len & 31U;
        const uint64_t low = (uint64_t)p[k] | ((uint64_t)p[k + 1U] << 32U);
        const uint64_t top = (uint64_t)p[k + 2U];
        const uint32_t back = 64U - s;
        *g = (s == 0U) ? low : ((low >> s) | (top << back));
    }
    return n & 3U;
}

/* n mod 4 with ax - n pi/2 = y0 + y1, for finite ax >= K_MEDIUM_LIMIT (Payne-Hanek) */
static uint32_t rem_pio2_large(ap_real_t ax, ap_real_t *y0, ap_real_t *y1)
{
    int32_t q;
    const ap_mant_t m = significand(ax, &q);
    bool neg;
    uint64_t g;
    uint32_t len;
    const uint32_t n = rem_pio2_bits(m, q, &neg, &g, &len);
    ap_real_t h = K_ZERO;
    ap_real_t l = K_ZERO;
    if (len != 0U) {
#if defined(AP_SCALAR_DOUBLE)
        const uint64_t g_hi = g >> 11U; /* g 2^-64 = a + b, both exact */
        const uint64_t g_lo = g & 0x7FFU;
        const ap_real_t a = (ap_real_t)g_hi * 0x1p-53;
        const ap_real_t b = (ap_real_t)g_lo * 0x1p-64;
#else
        const uint32_t g_hi = (uint32_t)(g >> 40U); /* the top 48 bits of g 2^-64 = a + b */
        const uint32_t g_lo = (uint32_t)((g >> 16U) & 0xFFFFFFU);
        const ap_real_t a = (ap_real_t)g_hi * 0x1p-24F;
        const ap_real_t b = (ap_real_t)g_lo * 0x1p-48F;
#endif
        const ap_real_t hi = a * K_PIO2_HI;
        const ap_real_t lo = two_prod_err(a, K_PIO2_HI, hi) + ((a * K_PIO2_LO) + (b * K_PIO2_HI));
        const ap_real_t s = hi + lo;
        const int32_t e = (int32_t)len - 190;
        h = scale2(s, e);
        l = scale2(lo - (s - hi), e);
    }
    *y0 = neg ? -h : h;
    *y1 = neg ? -l : l;
    return n;
}

static uint32_t rem_pio2(ap_real_t ax, ap_real_t *y0, ap_real_t *y1)
{
    return (ax < K_MEDIUM_LIMIT) ? rem_pio2_medium(ax, y0, y1) : rem_pio2_large(ax, y0, y1);
}

/* sin(ax) for q = 0, cos(ax) = sin(ax + pi/2) for q = 1, for finite ax >~ pi/4: with
 * ax - n pi/2 = y0 + y1, the kernel of quadrant (n + q) mod 4 */
static ap_real_t sin_cos_reduced(ap_real_t ax, uint32_t q)
{
    ap_real_t y0;
    ap_real_t y1;
    const uint32_t n = (rem_pio2(ax, &y0, &y1) + q) & 3U;
    ap_real_t r;
    if (n == 0U) {
        r = ksin(y0, y1);
    } else if (n == 1U) {
        r = kcos(y0, y1);
    } else if (n == 2U) {
        r = -ksin(y0, y1);
    } else {
        r = -kcos(y0, y1);
    }
    return r;
}

ap_real_t ap_math_sin(ap_real_t x)
{
    const ap_real_t ax = abs_real(x);
    ap_real_t r;
    if (ax < K_PIO4_LIMIT) {
        if (ax < K_TINY) {
            r = x;
        } else {
            const ap_real_t z = x * x;
            const ap_real_t w = z * z;
            const ap_real_t p =
                (K_S2 + (z * (K_S3 + (z * K_S4)))) + ((z * w) * (K_S5 + (z * K_S6)));
            r = x + ((z * x) * (K_S1 + (z * p)));
        }
    } else if (!(ax <= K_MAX)) {
        r = x * K_ZERO; /* NaN */
    } else {
        const ap_real_t s = sin_cos_reduced(ax, 0U);
        r = (x > K_ZERO) ? s : -s;
    }
    return r;
}

ap_real_t ap_math_cos(ap_real_t x)
{
    const ap_real_t ax = abs_real(x);
    ap_real_t r;
    if (ax < K_PIO4_LIMIT) {
        r = (ax < K_TINY) ? K_ONE : kcos(x, K_ZERO);
    } else if (!(ax <= K_MAX)) {
        r = x * K_ZERO; /* NaN */
    } else {
        r = sin_cos_reduced(ax, 1U);
    }
    return r;
}

/* --- tanh, through expm1 ----------------------------------------------------------------- */

/* *hxs = x^2 / 2 (rounded) and the e of fdlibm's expm1 for |x| <= ~0.35:
 * e^x - 1 = x - (x e - hxs) */
static ap_real_t expm1_poly(ap_real_t x, ap_real_t *hxs)
{
    const ap_real_t hfx = K_HALF * x;
    const ap_real_t h = x * hfx;
    const ap_real_t r1 =
        K_ONE + (h * (K_Q1 + (h * (K_Q2 + (h * (K_Q3 + (h * (K_Q4 + (h * K_Q5)))))))));
    const ap_real_t t = K_THREE - (r1 * hfx);
    *hxs = h;
    return h * ((r1 - t) / (K_SIX - (x * t)));
}

/* k with x = k ln 2 + r + c, for |x| >= 0.5 ln 2 */
static int32_t expm1_reduce(ap_real_t x, ap_real_t ax, ap_real_t *r, ap_real_t *c)
{
    ap_real_t hi;
    ap_real_t lo;
    int32_t k;
    if (ax < K_ONE_HALF_LN2) {
        if (x > K_ZERO) {
            hi = x - K_LN2_HI;
            lo = K_LN2_LO;
            k = 1;
        } else {
            hi = x + K_LN2_HI;
            lo = -K_LN2_LO;
            k = -1;
        }
    } else {
        const ap_real_t kk = (K_INVLN2 * x) + ((x > K_ZERO) ? K_HALF : -K_HALF);
        k = (int32_t)kk; /* truncation */
        const ap_real_t t = (ap_real_t)k;
        hi = x - (t * K_LN2_HI); /* exact */
        lo = t * K_LN2_LO;
    }
    const ap_real_t rr = hi - lo;
    *r = rr;
    *c = (hi - rr) - lo;
    return k;
}

/* e^x - 1 for finite |x| < 88 (float) or 700 (double); tanh calls it on [2, 44] */
static ap_real_t expm1_real(ap_real_t x0)
{
    const ap_real_t ax = abs_real(x0);
    ap_real_t y;
    if (ax < K_HALF_LN2) {
        if (ax < K_TINY_EXPM1) {
            y = x0;
        } else {
            ap_real_t hxs;
            const ap_real_t e = expm1_poly(x0, &hxs);
            y = x0 - ((x0 * e) - hxs);
        }
    } else {
        ap_real_t x;
        ap_real_t c;
        const int32_t k = expm1_reduce(x0, ax, &x, &c);
        ap_real_t hxs;
        ap_real_t e = expm1_poly(x, &hxs);
        e = (x * (e - c)) - c;
        e -= hxs; /* e^x0 - 1 = 2^k (1 + x - e) - 1 from here */
        if (k == -1) {
            y = (K_HALF * (x - e)) - K_HALF;
        } else if (k == 1) {
            y = (x < -K_QUARTER) ? (-K_TWO * (e - (x + K_HALF))) : (K_ONE + (K_TWO * (x - e)));
        } else if ((k <= -2) || (k > 56)) {
            y = K_ONE - (e - x);
            y = scale2(y, k) - K_ONE;
        } else { /* 2 <= k <= 56: p = 2^k and 1 / p exact, so y p is scale2(y, k) */
            const ap_real_t p = scale2(K_ONE, k);
            if (k < 20) {
                y = (K_ONE - (K_ONE / p)) - (e - x);
            } else {
                y = x - (e + (K_ONE / p));
                y += K_ONE;
            }
            y = y * p;
        }
    }
    return y;
}

/* e^x - 1 = *lo + the result (normalised), to ~2^-58 relative (double), for
 * -2 <= x <= -2^-27: the terms of 2^k (1 + r + r^2/2 - e1) - 1 summed with r^2/2 exact and
 * each large sum's rounding error kept */
static ap_real_t expm1_dd(ap_real_t x0, ap_real_t *lo_out)
{
    ap_real_t hi;
    ap_real_t lo;
    if (x0 > -K_HALF_LN2) { /* k = 0: x + hxs - x e */
        ap_real_t hxs;
        const ap_real_t e = expm1_poly(x0, &hxs);
        hi = x0 + hxs;
        lo = (((x0 - hi) + hxs) + two_prod_err(x0, K_HALF * x0, hxs)) - (x0 * e);
    } else {
        ap_real_t x;
        ap_real_t c;
        const int32_t k = expm1_reduce(x0, -x0, &x, &c);
        ap_real_t hxs;
        const ap_real_t e = expm1_poly(x, &hxs);
        const ap_real_t e1 = (x * (e - c)) - c;
        const ap_real_t ehxs = two_prod_err(x, K_HALF * x, hxs);
        if (k == -1) { /* -0.5 + (x + hxs - e1) / 2 */
            const ap_real_t a = K_HALF * x;
            hi = a - K_HALF;
            lo = (-K_HALF - hi) + a;
            const ap_real_t b = K_HALF * hxs;
            const ap_real_t h2 = hi + b;
            lo += (((hi - h2) + b) + (K_HALF * ehxs)) - (K_HALF * e1);
            hi = h2;
        } else { /* k = -2 or -3: 2^k (1 + x + hxs - e1) - 1 */
            hi = K_ONE + x;
            lo = (K_ONE - hi) + x;
            const ap_real_t h2 = hi + hxs;
            lo += (((hi - h2) + hxs) + ehxs) - e1;
            /* 2^k once: y * 2^k is scale2(y, k) (y / 2^-k), the same exact value rounded once;
             * x0 > -2 (tanh's |x| < 1) keeps kk > -3.4, so k is -3 when not -2 */
            const ap_real_t p2k = (k == -2) ? K_QUARTER : K_EIGHTH;
            const ap_real_t ys = h2 * p2k;
            hi = ys - K_ONE;
            lo = ((-K_ONE - hi) + ys) + (lo * p2k);
        }
    }
    const ap_real_t h = hi + lo;
    *lo_out = lo - (h - hi);
    return h;
}

ap_real_t ap_math_tanh(ap_real_t x)
{
    const ap_real_t ax = abs_real(x);
    ap_real_t r;
    if (ax >= K_TANH_ONE) {
        r = (x > K_ZERO) ? K_ONE : -K_ONE;
    } else if (!(ax < K_TANH_ONE)) {
        r = x + x; /* NaN */
    } else if (ax < K_TINY_TANH) {
        r = x;
    } else {
        ap_real_t z;
        if (ax >= K_ONE) { /* 1 - 2 / (e^(2|x|) + 1) */
            z = K_ONE - (K_TWO / (expm1_real(K_TWO * ax) + K_TWO));
        } else { /* -t / (t + 2), t = e^(-2|x|) - 1, in double-double */
            ap_real_t tl;
            const ap_real_t th = expm1_dd(-K_TWO * ax, &tl);
            const ap_real_t d = th + K_TWO;
            const ap_real_t dl = ((K_TWO - d) + th) + tl;
            z = -th / d;
            const ap_real_t p = z * d;
            z += ((((-th - p) - two_prod_err(z, d, p)) - tl) - (z * dl)) / d;
        }
        r = (x > K_ZERO) ? z : -z;
    }
    return r;
}

/* --- fmod -------------------------------------------------------------------------------- */

ap_real_t ap_math_fmod(ap_real_t a, ap_real_t m)
{
    const ap_real_t ax = abs_real(a);
    const ap_real_t am = abs_real(m);
    ap_real_t r;
    if ((!(ax <= K_MAX)) || (!(am > K_ZERO))) {
        r = (a * K_ZERO) / (m * K_ZERO); /* NaN: a infinite or NaN, m zero or NaN */
    } else if (ax < am) {
        r = a; /* also for m infinite */
    } else {
        int32_t ea;
        int32_t em;
        const ap_mant_t ma = significand(ax, &ea);
        const ap_mant_t mm = significand(am, &em);
        ap_mant_t rem = ma % mm;
        int32_t d = ea - em; /* >= 0: ax >= am */
        while (d > 0) {      /* rem 2^d mod mm, 8 bits at a time (rem < 2^K_MANT_BITS) */
            const int32_t step = (d < 8) ? d : 8;
            rem = (ap_mant_t)(rem << (uint32_t)step) % mm;
            d -= step;
        }
        const ap_real_t v = scale2((ap_real_t)rem, em); /* exact: fmod's result is */
        r = (a < K_ZERO) ? -v : v;
    }
    return r;
}

#endif /* AP_SCALAR_DOUBLE || AP_SCALAR_FLOAT */
