/* test_common.c - the shared helpers (autopilot/controllers/common.py): sat, max with
 * Python's tie rule, wrap_pi (CPython's float %), conditional integration. */
#include <math.h>

#include "ap_test.h"

static void test_sat_max(void)
{
    CHECK(ap_d(ap_sat(ap_s(2.0), ap_s(-1.0), ap_s(1.0))) == 1.0);
    CHECK(ap_d(ap_sat(ap_s(-2.0), ap_s(-1.0), ap_s(1.0))) == -1.0);
    CHECK(ap_d(ap_sat(ap_s(0.25), ap_s(-1.0), ap_s(1.0))) == 0.25);
    CHECK(ap_d(ap_sat_sym(ap_s(-3.0), ap_s(0.5))) == -0.5);
    CHECK(ap_d(ap_max(ap_s(1.0), ap_s(2.0))) == 2.0 && ap_d(ap_max(ap_s(2.0), ap_s(1.0))) == 2.0);
    CHECK(ap_count_up(UINT32_MAX) == UINT32_MAX && ap_count_up(1U) == 2U);
#if !defined(AP_SCALAR_FIXED)
    /* Python's max(a, b) returns a unless b > a: max(-0.0, 0.0) is -0.0 */
    CHECK(signbit(ap_d(ap_max(ap_s(-0.0), ap_s(0.0)))) != 0);
#endif
}

static void test_wrap_pi(void)
{
    /* CPython: (a + pi) % (2 pi) - pi; the values below are what Python prints */
    const double pi = AP_TEST_PI;
    const double cases[][2] = {
        {0.0, 0.0},
        {pi, -pi},
        {-pi, -pi},
        {1.5 * pi, -1.5707963267948966},
        {-1.5 * pi, 1.5707963267948966},
        {7.0, 0.7168146928204138},
        {-7.0, -0.7168146928204138},
        {100.0, -0.5309649148733762},
    };
    const double tol = (ap_lsb() == 0.0) ? 0.0 : 4.0 * ap_lsb() * 8.0 + 1e-6;
    for (size_t i = 0U; i < sizeof(cases) / sizeof(cases[0]); ++i) {
        CHECK_CLOSE(ap_d(ap_wrap_pi(ap_s(cases[i][0]))), cases[i][1], tol);
    }
#if defined(AP_SCALAR_FIXED)
    /* integer arithmetic: the identity on [-pi, pi) */
    for (ap_scalar_t x = -AP_FIX_PI; x < AP_FIX_PI; x += 997) {
        CHECK(ap_wrap_pi(x) == x);
    }
#endif
}

static void test_integrate_clamped(void)
{
    const ap_scalar_t dt = ap_s(0.5);
    const ap_integ_t i0 = ap_host_integ_from_double(1.0);
    const double tol = 1e-15 + ap_lsb();
    /* not saturated: integrates */
    CHECK_CLOSE(ap_host_integ_to_double(ap_integrate_clamped(i0, ap_s(1.0), dt, false, false,
                                                             ap_s(1.0))), 1.5, tol);
    /* saturated high, pushing up: held; pulling down: integrates */
    CHECK(ap_host_integ_to_double(ap_integrate_clamped(i0, ap_s(1.0), dt, true, false,
                                                       ap_s(1.0))) == 1.0);
    CHECK_CLOSE(ap_host_integ_to_double(ap_integrate_clamped(i0, ap_s(-1.0), dt, true, false,
                                                             ap_s(1.0))), 0.5, tol);
    /* negative gain sign flips the direction */
    CHECK(ap_host_integ_to_double(ap_integrate_clamped(i0, ap_s(-1.0), dt, true, false,
                                                       ap_s(-1.0))) == 1.0);
    CHECK(ap_host_integ_to_double(ap_integrate_clamped(i0, ap_s(1.0), dt, false, true,
                                                       ap_s(-1.0))) == 1.0);
    /* the integrator format keeps increments far below one LSB of the scalar */
    ap_integ_t acc = ap_integ_zero();
    for (int k = 0; k < 10000; ++k) {
        acc = ap_integ_add(acc, ap_s(1e-3), ap_s(0.01)); /* 1e-5 per step: < 1 LSB of Q16.16 */
    }
    /* the sum of the (represented) products, to the integrator format's precision: exact in
     * Q32.32, within the rounding of each float product for the float pair (a plain float
     * sum would be off by ~4e-5 here) */
    CHECK_CLOSE(ap_host_integ_to_double(acc), 10000.0 * ap_d(ap_s(1e-3)) * ap_d(ap_s(0.01)),
                1e-12 + 10000.0 * 1e-5 * 1.2e-7);
}

/* tests/test_feedback.py's table of actuator_limited: limits -5 .. 20, threshold 1 */
static void test_actuator_limited(void)
{
    const double cases[][4] = {
        /* measured, commanded, up, down */
        {5.0, 5.0, 0.0, 0.0},   {5.0, 5.9, 0.0, 0.0},   {5.0, 6.5, 1.0, 0.0},
        {5.0, 3.5, 0.0, 1.0},   {19.0, 19.0, 1.0, 0.0}, {18.9, 18.9, 0.0, 0.0},
        {-4.0, -4.0, 0.0, 1.0}, {20.0, 15.0, 1.0, 1.0},
    };
    for (size_t i = 0U; i < sizeof(cases) / sizeof(cases[0]); ++i) {
        const ap_limited_t l = ap_actuator_limited(ap_s(cases[i][0]), ap_s(cases[i][1]),
                                                   ap_s(-5.0), ap_s(20.0), ap_s(1.0));
        CHECK(l.up == (cases[i][2] != 0.0) && l.down == (cases[i][3] != 0.0));
    }
    const ap_limited_t none = ap_actuator_limited(ap_s((double)NAN), ap_s(5.0), ap_s(-5.0),
                                                  ap_s(20.0), ap_s(1.0));
    CHECK(!none.up && !none.down); /* no feedback */
}

int main(void)
{
    test_sat_max();
    test_wrap_pi();
    test_integrate_clamped();
    test_actuator_limited();
    return ap_test_done("common");
}
