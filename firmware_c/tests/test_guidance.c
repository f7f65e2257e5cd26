/* test_guidance.c - ap_guidance.h, line-of-sight waypoint guidance (double and float builds):
 * the law on a leg (heading back onto the line by atan(e / lookahead)), the circle of
 * acceptance and the next leg, the heading wrap, the hold after the last waypoint, non-finite
 * input, parameter checks, and atan / atan2 / sqrt against libm. Bit identity of the double
 * build with autopilot/guidance.py is tests/test_c_guidance.py. */
#include <math.h>
#include <string.h>

#include "ap_guidance.h"
#include "ap_test.h"

#if defined(AP_SCALAR_DOUBLE)
#define TOL 1e-14
#else
#define TOL 2e-6
#endif

static ap_guidance_params_t two_legs(void)
{
    ap_guidance_params_t p;
    memset(&p, 0, sizeof p);
    p.lookahead_m = (ap_real_t)8.0;
    p.radius_m = (ap_real_t)2.0;
    p.wp_x[0] = (ap_real_t)100.0;
    p.wp_y[0] = (ap_real_t)0.0;
    p.wp_z[0] = (ap_real_t)5.0;
    p.wp_x[1] = (ap_real_t)100.0;
    p.wp_y[1] = (ap_real_t)100.0;
    p.wp_z[1] = (ap_real_t)10.0;
    p.n_wp = 2U;
    return p;
}

static void step_at(const ap_guidance_params_t *p, ap_guidance_state_t *st, double x, double y,
                    ap_guidance_output_t *out)
{
    const ap_guidance_input_t in = {(ap_real_t)x, (ap_real_t)y};
    ap_guidance_step(p, st, &in, out, (ap_real_t)0.01);
}

static void test_law_acceptance_hold(void)
{
    const ap_guidance_params_t p = two_legs();
    ap_guidance_state_t st;
    ap_guidance_output_t out;
    CHECK(ap_guidance_params_valid(&p));
    ap_guidance_init(&p, &st);
    step_at(&p, &st, 0.0, 0.0, &out);
    CHECK((double)out.psi_d == 0.0 && (double)out.depth_d == 5.0 && out.reached == -1);
    step_at(&p, &st, 50.0, 3.0, &out); /* east of the line: steer back west */
    CHECK_CLOSE((double)out.e_m, 3.0, TOL);
    CHECK_CLOSE((double)out.psi_d, -atan(3.0 / 8.0), TOL);
    step_at(&p, &st, 50.0, -3.0, &out);
    CHECK_CLOSE((double)out.psi_d, atan(3.0 / 8.0), TOL);
    step_at(&p, &st, 97.9, 0.0, &out);
    CHECK(out.reached == -1 && out.leg == 0U);
    step_at(&p, &st, 98.1, 0.0, &out);
    CHECK(out.reached == 0 && out.leg == 1U && (double)out.depth_d == 10.0);
    CHECK_CLOSE((double)out.psi_d, (AP_TEST_PI / 2.0) + atan(-1.9 / 8.0), 10.0 * TOL);
    step_at(&p, &st, 100.5, -50.0, &out);
    CHECK((double)out.psi_d >= -AP_TEST_PI && (double)out.psi_d < AP_TEST_PI);
    const ap_real_t kept = out.psi_d;
    const uint32_t leg = st.leg;
    step_at(&p, &st, (double)NAN, 0.0, &out);
    CHECK(st.nan_count == 1U && out.psi_d == kept && st.leg == leg && out.reached == -1);
    const ap_guidance_input_t in = {(ap_real_t)0.0, (ap_real_t)0.0};
    ap_guidance_step(&p, &st, &in, &out, (ap_real_t)INFINITY);
    CHECK(st.nan_count == 2U && out.psi_d == kept);
    step_at(&p, &st, 100.0, 99.0, &out);
    CHECK(out.done && out.reached == 1 && (double)out.depth_d == 10.0 && out.psi_d == kept);
    step_at(&p, &st, 0.0, 0.0, &out);
    CHECK(out.done && out.reached == -1 && out.leg == 2U);
    ap_guidance_reset(&st);
    CHECK(st.leg == 0U && !st.started);
}

static void test_params_valid(void)
{
    ap_guidance_params_t p = two_legs();
    p.n_wp = 0U;
    CHECK(!ap_guidance_params_valid(&p));
    p.n_wp = AP_GUIDANCE_WP_MAX + 1U;
    CHECK(!ap_guidance_params_valid(&p));
    p = two_legs();
    p.lookahead_m = (ap_real_t)0.0;
    CHECK(!ap_guidance_params_valid(&p));
    p = two_legs();
    p.wp_z[1] = (ap_real_t)NAN;
    CHECK(!ap_guidance_params_valid(&p));
}

static void test_functions_against_libm(void)
{
    double worst[3] = {0.0, 0.0, 0.0};
    for (int i = -4000; i <= 4000; ++i) {
        const double x = (double)i * 0.01 * (double)(1 + ((i * i) % 97));
        const double y = (double)((i * 37) % 1001) - 500.0;
        const double g[3] = {(double)ap_guidance_atan((ap_real_t)x),
                             (double)ap_guidance_atan2((ap_real_t)y, (ap_real_t)x),
                             (double)ap_guidance_sqrt((ap_real_t)fabs(x))};
        const double w[3] = {atan((double)(ap_real_t)x),
                             atan2((double)(ap_real_t)y, (double)(ap_real_t)x),
                             sqrt((double)(ap_real_t)fabs(x))};
        for (int k = 0; k < 3; ++k) {
            const double err = fabs(g[k] - w[k]) / fmax(fabs(w[k]), 1e-300);
            worst[k] = fmax(worst[k], err);
        }
    }
    for (int k = 0; k < 3; ++k) {
        CHECK(worst[k] <= TOL);
    }
    CHECK((double)ap_guidance_atan2((ap_real_t)0.0, (ap_real_t)-1.0) == (double)(ap_real_t)AP_TEST_PI);
    CHECK((double)ap_guidance_atan2((ap_real_t)0.0, (ap_real_t)0.0) == 0.0);
}

int main(void)
{
    test_law_acceptance_hold();
    test_params_valid();
    test_functions_against_libm();
    return ap_test_done("guidance");
}
