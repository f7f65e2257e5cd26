/* test_math.c - ap_math.h, the double and float builds' sin, cos, tanh and fmod (no libm):
 * against this machine's libm over a dense sweep and pseudo-random arguments (the float build
 * against libm's double functions: within 1 ulp of the float nearest the true value), special
 * values, and fmod equal to libm's bit for bit. Bit identity of the double build with the
 * Python mirror is tests/test_detmath.py; accuracy against a 40-digit reference is there too. */
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "ap_math.h"
#include "ap_test.h"

#define N_SWEEP 400001U
#define N_RANDOM 200000U

static uint64_t rng_state = 0x9E3779B97F4A7C15U;

static uint64_t next_u64(void) /* xorshift64* */
{
    rng_state ^= rng_state >> 12U;
    rng_state ^= rng_state << 25U;
    rng_state ^= rng_state >> 27U;
    return rng_state * 2685821657736338717U;
}

static double uniform(double lo, double hi)
{
    const double u = (double)(next_u64() >> 11U) * 0x1p-53;
    return lo + ((hi - lo) * u);
}

/* one unit in the last place of the build's type at magnitude |v| */
static double ulp_at(double v)
{
    const double a = fabs(v);
#if defined(AP_SCALAR_DOUBLE)
    return nextafter(a, INFINITY) - a;
#else
    const float f = (float)a;
    return (double)(nextafterf(f, INFINITY) - f);
#endif
}

typedef struct {
    const char *name;
    double max_ulp;
    double at;
    size_t over; /* arguments beyond the allowed error */
} stat_t;

static void stat_add(stat_t *s, double x, double got, double want, double allowed)
{
    const double u = (got == want) ? 0.0 : fabs(got - want) / ulp_at(want);
    if (u > s->max_ulp) {
        s->max_ulp = u;
        s->at = x;
    }
    if (u > allowed) {
        s->over++;
    }
}

static void stat_report(const stat_t *s)
{
    printf("%-10s max %.3f ulp against libm (at %.17g)\n", s->name, s->max_ulp, s->at);
    CHECK(s->over == 0U);
}

/* double: within 1 ulp of libm for sin and cos; tanh within 2 (glibc's tanh is up to 1.9
 * ulp from the true value, ours 0.54: tests/test_detmath.py). float: against libm's double
 * value, within 1 float ulp (the true value lies between the result and its neighbour). */
#if defined(AP_SCALAR_DOUBLE)
#define ALLOWED_SINCOS 1.0
#define ALLOWED_TANH 2.0
#define REAL_MAX DBL_MAX
#define REAL_MAX_EXP 1024
#define REAL_TINY_EXP (-1074)
#else
#define ALLOWED_SINCOS 1.0
#define ALLOWED_TANH 1.0
#define REAL_MAX FLT_MAX
#define REAL_MAX_EXP 128
#define REAL_TINY_EXP (-149)
#endif

static void check_at(stat_t *s, double x)
{
    const ap_real_t xr = (ap_real_t)x;
    const double xd = (double)xr;
    stat_add(&s[0], xd, (double)ap_math_sin(xr), sin(xd), ALLOWED_SINCOS);
    stat_add(&s[1], xd, (double)ap_math_cos(xr), cos(xd), ALLOWED_SINCOS);
    stat_add(&s[2], xd, (double)ap_math_tanh(xr), tanh(xd), ALLOWED_TANH);
}

static void test_accuracy(void)
{
    stat_t s[3] = {{"sin", 0.0, 0.0, 0U}, {"cos", 0.0, 0.0, 0U}, {"tanh", 0.0, 0.0, 0U}};
    for (size_t i = 0U; i < N_SWEEP; i++) { /* dense: [-8, 8] */
        check_at(s, -8.0 + ((16.0 * (double)i) / (double)(N_SWEEP - 1U)));
    }
    for (size_t i = 0U; i < N_RANDOM; i++) {
        check_at(s, uniform(-1.0, 1.0));
        check_at(s, uniform(-30.0, 30.0));
        check_at(s, uniform(-1e6, 1e6));
        /* |x| = u 2^e, e up to the type's largest exponent: the Payne-Hanek reduction */
        const double e = floor(uniform(0.0, (double)REAL_MAX_EXP));
        check_at(s, ldexp(uniform(-1.0, 1.0), (int)e));
    }
    for (size_t i = 0U; i < 3U; i++) {
        stat_report(&s[i]);
    }
}

static void test_special_values(void)
{
    const ap_real_t zero = (ap_real_t)0.0;
    const ap_real_t inf = (ap_real_t)INFINITY;
    const ap_real_t nan_ = (ap_real_t)NAN;
    CHECK(ap_math_sin(zero) == zero && !signbit(ap_math_sin(zero)));
    CHECK(ap_math_sin(-zero) == zero && signbit(ap_math_sin(-zero)));
    CHECK(ap_math_cos(zero) == (ap_real_t)1.0 && ap_math_cos(-zero) == (ap_real_t)1.0);
    CHECK(ap_math_tanh(-zero) == zero && signbit(ap_math_tanh(-zero)));
    CHECK(isnan(ap_math_sin(inf)) && isnan(ap_math_cos(-inf)) && isnan(ap_math_sin(nan_)));
    CHECK(isnan(ap_math_cos(nan_)) && isnan(ap_math_tanh(nan_)));
    CHECK(ap_math_tanh(inf) == (ap_real_t)1.0 && ap_math_tanh(-inf) == (ap_real_t)-1.0);
    CHECK(ap_math_tanh((ap_real_t)22.0) == (ap_real_t)1.0);
    CHECK(ap_math_tanh((ap_real_t)1e-30) == (ap_real_t)1e-30);
    CHECK(ap_math_sin((ap_real_t)1e-30) == (ap_real_t)1e-30);
    /* the nearest ap_real_t to pi/2: sin rounds to 1, cos is libm's (the exact value's rounding) */
    const ap_real_t pio2 = (ap_real_t)1.5707963267948966;
    CHECK(ap_math_sin(pio2) == (ap_real_t)1.0 && ap_math_sin(-pio2) == (ap_real_t)-1.0);
#if defined(AP_SCALAR_DOUBLE)
    CHECK(ap_math_cos(pio2) == 6.123233995736766e-17);
    CHECK(ap_math_sin(3.141592653589793) == 1.2246467991473532e-16);
#else
    CHECK(ap_math_cos(pio2) == -4.37113883e-08F);
#endif
    /* the largest finite argument: the last word of the 2/pi table is used */
    CHECK(fabs((double)ap_math_sin(REAL_MAX) - sin((double)REAL_MAX)) <=
          ulp_at(sin((double)REAL_MAX)));
}

/* fmod is exact, so any correct implementation gives libm's bits */
static void check_fmod(size_t *bad, ap_real_t a, ap_real_t m)
{
#if defined(AP_SCALAR_DOUBLE)
    const ap_real_t want = fmod(a, m);
#else
    const ap_real_t want = fmodf(a, m);
#endif
    const ap_real_t got = ap_math_fmod(a, m);
    const bool same = (isnan(got) && isnan(want)) ||
                      ((got == want) && (signbit(got) == signbit(want)));
    if (!same) {
        if (*bad < 5U) {
            printf("fmod(%.17g, %.17g) = %.17g, libm %.17g\n", (double)a, (double)m,
                   (double)got, (double)want);
        }
        (*bad)++;
    }
}

static void test_fmod(void)
{
    size_t bad = 0U;
    const ap_real_t two_pi = (ap_real_t)6.283185307179586;
    for (size_t i = 0U; i < N_RANDOM; i++) {
        check_fmod(&bad, (ap_real_t)uniform(-100.0, 100.0), two_pi);
        check_fmod(&bad, (ap_real_t)uniform(-1e6, 1e6), (ap_real_t)uniform(-10.0, 10.0));
        const double ea = floor(uniform(-140.0, (double)REAL_MAX_EXP));
        const double em = floor(uniform(-160.0, 40.0));
        check_fmod(&bad, (ap_real_t)ldexp(uniform(-1.0, 1.0), (int)ea),
                   (ap_real_t)ldexp(uniform(-1.0, 1.0), (int)em));
    }
    const ap_real_t tiny = (ap_real_t)ldexp(1.0, REAL_TINY_EXP);
    const ap_real_t specials[] = {(ap_real_t)0.0, (ap_real_t)-0.0, (ap_real_t)1.0, two_pi,
                                  -two_pi, (ap_real_t)INFINITY, (ap_real_t)-INFINITY,
                                  (ap_real_t)NAN, tiny, (ap_real_t)3.0 * tiny,
                                  (ap_real_t)1e30};
    const size_t n = sizeof(specials) / sizeof(specials[0]);
    for (size_t i = 0U; i < n; i++) {
        for (size_t j = 0U; j < n; j++) {
            check_fmod(&bad, specials[i], specials[j]);
        }
    }
    printf("fmod: %zu of %zu differ from libm\n", bad, (3U * (size_t)N_RANDOM) + (n * n));
    CHECK(bad == 0U);
}

#if defined(AP_SCALAR_FLOAT)
/* math_ref.c: the same source with the fused multiply-add the Cortex-M4F build uses for
 * two_prod_err and with fdlibm's tanh limit 22 */
float ap_ref_sin(float x);
float ap_ref_cos(float x);
float ap_ref_tanh(float x);

static uint32_t float_bits(float f)
{
    uint32_t u;
    memcpy(&u, &f, sizeof u);
    return u;
}

static float bits_float(uint32_t u)
{
    float f;
    memcpy(&f, &u, sizeof f);
    return f;
}

typedef float (*fn_t)(float);

/* the floats from lo up to (not incl.) hi, every step-th, and their negatives: how many differ
 * (the first few printed unless quiet) */
static size_t count_differ(fn_t f, fn_t ref, float lo, float hi, uint32_t step, bool quiet,
                           size_t *n)
{
    size_t bad = 0U;
    for (uint32_t u = float_bits(lo); u < float_bits(hi); u += step) {
        for (uint32_t sign = 0U; sign < 2U; sign++) {
            const float x = bits_float(u | (sign << 31U));
            const uint32_t got = float_bits(f(x));
            const uint32_t want = float_bits(ref(x));
            if (got != want) {
                if ((!quiet) && (bad < 5U)) {
                    printf("x = %a: 0x%08x, the reference 0x%08x\n", (double)x, got, want);
                }
                bad++;
            }
            (*n)++;
        }
    }
    return bad;
}

/* The float build's shortcuts change no bit. tanh: every float of 0.5 <= |x| < 1 (expm1_dd's
 * k = -2, -3 with two_prod_err twice; the heading law's worst ticks on the Cortex-M4), every
 * 251st elsewhere from 2^-28 (k = 0 and -1; expm1 from 1; +-1 from 9.25, no expm1) and every
 * 4099th beyond 22; sin and cos: every 4099th finite float (two_prod_err in Payne-Hanek beyond
 * 2^7 pi/2). A one-off run over every float of |x| < 32 (2.2e9, both builds against the
 * source before the shortcuts) found no difference either. */
static void test_same_bits_as_the_reference(void)
{
    size_t n = 0U;
    size_t bad = count_differ(ap_math_tanh, ap_ref_tanh, 0.5F, 1.0F, 1U, false, &n);
    bad += count_differ(ap_math_tanh, ap_ref_tanh, 0x1p-28F, 0.5F, 251U, false, &n);
    bad += count_differ(ap_math_tanh, ap_ref_tanh, 1.0F, 22.0F, 251U, false, &n);
    bad += count_differ(ap_math_tanh, ap_ref_tanh, 22.0F, INFINITY, 4099U, false, &n);
    printf("tanh: %zu of %zu differ from the FMA build with the limit 22\n", bad, n);
    CHECK(bad == 0U);
    CHECK(n > 18000000U);
    n = 0U;
    bad = count_differ(ap_math_sin, ap_ref_sin, 0.0F, INFINITY, 4099U, false, &n);
    bad += count_differ(ap_math_cos, ap_ref_cos, 0.0F, INFINITY, 4099U, false, &n);
    printf("sin, cos: %zu of %zu differ from the FMA build\n", bad, n);
    CHECK(bad == 0U);
    /* negative control: another function differs at every argument */
    size_t m = 0U;
    CHECK(count_differ(ap_math_tanh, ap_ref_sin, 0.5F, 0.5001F, 1U, true, &m) == m);
    CHECK(m > 1000U);
}
#endif

int main(void)
{
    test_accuracy();
    test_special_values();
    test_fmod();
#if defined(AP_SCALAR_FLOAT)
    test_same_bits_as_the_reference();
#endif
    return ap_test_done("math");
}
