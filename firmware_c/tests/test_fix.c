/* test_fix.c - Q16.16 arithmetic and functions (ap_fix.h) against exact references:
 * rounding of mul and div (integer reference), saturation, the accumulator, and the error
 * bounds of sin, cos (exhaustive on +-8 pi, strided on the whole range) and tanh (exhaustive
 * on +-8, strided beyond) against libm in double. Runs in every variant (the fixed-point
 * functions are always compiled). */
#include <math.h>
#include <stdio.h>

#include "ap_fix.h"
#include "ap_test.h"

#define LSB (1.0 / 65536.0)
#define FN_BOUND_LSB 0.51

static int64_t ref_round_div(int64_t n, int64_t d) /* n / d to nearest, ties away */
{
    int64_t q = n / d;
    const int64_t r = n % d;
    const int64_t ar = (r < 0) ? -r : r;
    const int64_t ad = (d < 0) ? -d : d;
    if (2 * ar >= ad) {
        q += ((n < 0) != (d < 0)) ? -1 : 1;
    }
    return q;
}

static int64_t ref_sat(int64_t x)
{
    return (x > INT32_MAX) ? INT32_MAX : ((x < -INT32_MAX) ? -INT32_MAX : x);
}

static uint32_t lcg(uint32_t *s)
{
    *s = (*s * 1664525U) + 1013904223U;
    return *s;
}

static void test_arithmetic(void)
{
    uint32_t seed = 20170614U;
    size_t bad_mul = 0U, bad_div = 0U;
    for (int i = 0; i < 200000; ++i) {
        /* magnitudes spread over the range: shift a random word */
        const ap_fix_t a = (ap_fix_t)((int32_t)lcg(&seed) >> (lcg(&seed) % 31U));
        ap_fix_t b = (ap_fix_t)((int32_t)lcg(&seed) >> (lcg(&seed) % 31U));
        if (a == AP_FIX_NAN || b == AP_FIX_NAN) {
            continue;
        }
        if (ap_fix_mul(a, b) != (ap_fix_t)ref_sat(ref_round_div((int64_t)a * b, 65536))) {
            bad_mul++;
        }
        if (b == 0) {
            b = 1;
        }
        if (ap_fix_div(a, b) != (ap_fix_t)ref_sat(ref_round_div((int64_t)a * 65536, b))) {
            bad_div++;
        }
    }
    printf("  mul: %zu, div: %zu mismatches against the integer reference (200000 pairs)\n",
           bad_mul, bad_div);
    CHECK(bad_mul == 0U && bad_div == 0U);
    /* saturation and the symmetric range */
    CHECK(ap_fix_add(AP_FIX_MAX, AP_FIX_ONE) == AP_FIX_MAX);
    CHECK(ap_fix_sub(AP_FIX_MIN, AP_FIX_ONE) == AP_FIX_MIN);
    CHECK(ap_fix_neg(AP_FIX_MIN) == AP_FIX_MAX && ap_fix_abs(AP_FIX_MIN) == AP_FIX_MAX);
    CHECK(ap_fix_mul(AP_FIX_C(300.0), AP_FIX_C(300.0)) == AP_FIX_MAX);
    CHECK(ap_fix_mul(AP_FIX_C(-300.0), AP_FIX_C(300.0)) == AP_FIX_MIN);
    CHECK(ap_fix_div(AP_FIX_ONE, 0) == AP_FIX_MAX && ap_fix_div(-AP_FIX_ONE, 0) == AP_FIX_MIN);
    CHECK(ap_fix_div(0, 0) == 0 && ap_fix_div(AP_FIX_C(1000.0), AP_FIX_C(0.01)) == AP_FIX_MAX);
    /* ties away from zero, both signs: 1.5 LSB * 0.5 = 0.75 LSB -> 1; -> -1 */
    CHECK(ap_fix_mul(3, AP_FIX_C(0.5)) == 2 && ap_fix_mul(-3, AP_FIX_C(0.5)) == -2);
    CHECK(ap_fix_mul(1, AP_FIX_C(0.5)) == 1 && ap_fix_mul(-1, AP_FIX_C(0.5)) == -1);
    CHECK(AP_FIX_C(1.54) == 100925 && AP_FIX_C(-1.54) == -100925 && AP_FIX_C(0.01) == 655);
    /* the accumulator: exact products, rounded read-out, division */
    ap_fix_acc_t acc = 0;
    for (int k = 0; k < 1000; ++k) {
        acc = ap_fix_acc_mac(acc, 1, 1); /* 2^-32 each */
    }
    CHECK(acc == 1000 && ap_fix_acc_value(acc) == 0);
    CHECK(ap_fix_acc_value((ap_fix_acc_t)AP_FIX_ONE * 32768) == 32768);
    CHECK(ap_fix_acc_mac(INT64_MAX - 1, AP_FIX_MAX, AP_FIX_MAX) == INT64_MAX);
    CHECK(ap_fix_acc_mac(-INT64_MAX + 1, AP_FIX_MAX, AP_FIX_MIN) == -INT64_MAX);
    CHECK(ap_fix_acc_div(AP_FIX_ACC_C(0.0025), AP_FIX_C(0.01)) == 16393); /* 0.25014: dt = 655 */
    CHECK(ap_fix_acc_div(1, 0) == AP_FIX_MAX && ap_fix_acc_div(INT64_MAX, 1) == AP_FIX_MAX);
}

typedef struct {
    double max_lsb;
    ap_fix_t worst;
    size_t n;
} fn_err_t;

static void fn_add(fn_err_t *e, ap_fix_t x, ap_fix_t got, double exact)
{
    const double err = fabs(((double)got * LSB) - exact) / LSB;
    if (!(err <= e->max_lsb)) {
        e->max_lsb = err;
        e->worst = x;
    }
    e->n++;
}

static void report(const char *name, const fn_err_t *e, const char *range)
{
    printf("  %-5s max error %.4f LSB (%.3e) at x = %.6f, %zu points (%s); bound %.2f LSB\n",
           name, e->max_lsb, e->max_lsb * LSB, (double)e->worst * LSB, e->n, range,
           FN_BOUND_LSB);
    CHECK(e->max_lsb <= FN_BOUND_LSB);
}

static void test_functions(void)
{
    fn_err_t es = {0.0, 0, 0U};
    fn_err_t ec = {0.0, 0, 0U};
    fn_err_t et = {0.0, 0, 0U};
    const ap_fix_t span = (ap_fix_t)(8.0 * AP_TEST_PI * 65536.0);
    for (ap_fix_t x = -span; x <= span; ++x) {
        const double xd = (double)x * LSB;
        fn_add(&es, x, ap_fix_sin(x), sin(xd));
        fn_add(&ec, x, ap_fix_cos(x), cos(xd));
    }
    for (int64_t x = -INT32_MAX; x <= INT32_MAX; x += 4099) {
        const double xd = (double)x * LSB;
        fn_add(&es, (ap_fix_t)x, ap_fix_sin((ap_fix_t)x), sin(xd));
        fn_add(&ec, (ap_fix_t)x, ap_fix_cos((ap_fix_t)x), cos(xd));
        fn_add(&et, (ap_fix_t)x, ap_fix_tanh((ap_fix_t)x), tanh(xd));
    }
    for (ap_fix_t x = -8 * AP_FIX_ONE; x <= 8 * AP_FIX_ONE; ++x) {
        fn_add(&et, x, ap_fix_tanh(x), tanh((double)x * LSB));
    }
    report("sin", &es, "every LSB on +-8 pi, every 4099th beyond");
    report("cos", &ec, "every LSB on +-8 pi, every 4099th beyond");
    report("tanh", &et, "every LSB on +-8, every 4099th beyond");
    /* exact values and symmetries */
    CHECK(ap_fix_sin(0) == 0 && ap_fix_cos(0) == AP_FIX_ONE && ap_fix_tanh(0) == 0);
    CHECK(ap_fix_tanh(AP_FIX_MAX) == AP_FIX_ONE && ap_fix_tanh(AP_FIX_MIN) == -AP_FIX_ONE);
    size_t odd = 0U;
    for (ap_fix_t x = 1; x < 20 * AP_FIX_ONE; x += 7) {
        if (ap_fix_sin(-x) != -ap_fix_sin(x) || ap_fix_tanh(-x) != -ap_fix_tanh(x) ||
            ap_fix_cos(-x) != ap_fix_cos(x)) {
            odd++;
        }
    }
    CHECK(odd == 0U);
}

int main(void)
{
    test_arithmetic();
    test_functions();
    return ap_test_done("fix");
}
