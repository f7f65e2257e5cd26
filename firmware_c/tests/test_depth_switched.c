/* test_depth_switched.c - nonlinear switched depth control: zero case, golden values (by hand
 * and the recorded mission), switching with hysteresis, the u floor, gain scheduling,
 * limits, non-finite input. */
#include <math.h>

#include "ap_test.h"

static ap_depth_input_t depth_in(double z, double z_d, double theta, double q, double w,
                                 double u)
{
    const ap_depth_input_t in = {ap_s(z), ap_s(z_d), ap_s(theta), ap_s(q),
                                 ap_s(w), ap_s(u),   false,       false};
    return in;
}

static double f_q_py(double theta, double w, double q)
{
    /* models.f_q with the design model at 1.54 m/s (generated defaults) */
    return -0.7046466408001945 * sin(theta) + 0.0 * cos(theta) + 4.593327615693591 * w +
           -0.5072198918972253 * q + 0.8429640937857407 * w * fabs(w) +
           -22.602645851204038 * q * fabs(q) + 0.0 * w * w + -0.01888360950607346 * q * q +
           -0.6457607395854701 * w * q + 0.0;
}

static void test_zero_and_golden(void)
{
    const ap_depth_switched_params_t *p = &ap_defaults_table_7_2.depth_switched;
    ap_depth_switched_state_t st;
    ap_depth_output_t out;
    ap_depth_switched_init(p, &st);
    CHECK(st.mode == AP_DEPTH_MODE_UNSET);
    ap_depth_input_t in = depth_in(0.0, 0.0, 0.0, 0.0, 0.0, 1.54);
    ap_depth_switched_step(p, &st, &in, &out, ap_s(0.01));
    CHECK(ap_d(out.delta_s) == 0.0 && ap_d(out.theta_d) == 0.0 && !out.saturated);
    CHECK(out.mode == AP_DEPTH_MODE_NEAR && st.switch_count == 0U);
    /* near law by hand, (5.18) multiplied out */
    const double z = 4.9, z_d = 5.0, th = 0.01, q = -0.005, w = 0.01, u = 1.5;
    in = depth_in(z, z_d, th, q, w, u);
    ap_depth_switched_step(p, &st, &in, &out, ap_s(0.01));
    const double e = z - z_d;
    const double want = (0.96 * e / u - (0.48 + 0.8 + 2.4) * th - 3.6 * q - f_q_py(th, w, q)) /
                        -1.6733365540764675;
    CHECK_CLOSE(ap_d(out.delta_s), want, AP_TOL(DELTA_S) + 1e-15);
    CHECK_CLOSE(ap_d(out.theta_d), 0.4 * e / u, AP_TOL(THETA_D));
    CHECK(out.mode == AP_DEPTH_MODE_NEAR && !out.saturated);
}

/* fq_w_terms false: Sec 5.3's f_q, without the w terms: the output does not depend on w and
 * is the hand law with f_q_py at w = 0 */
static void test_thesis_f_q(void)
{
    ap_depth_switched_params_t p = ap_defaults_table_7_2.depth_switched;
    CHECK(p.fq_w_terms);
    p.fq_w_terms = false;
    const double z = 4.9, z_d = 5.0, th = 0.01, q = -0.005, u = 1.5;
    const double e = z - z_d;
    const double want = (0.96 * e / u - (0.48 + 0.8 + 2.4) * th - 3.6 * q - f_q_py(th, 0.0, q)) /
                        -1.6733365540764675;
    const double with_w = (0.96 * e / u - (0.48 + 0.8 + 2.4) * th - 3.6 * q -
                           f_q_py(th, 0.2, q)) / -1.6733365540764675;
    CHECK(fabs(want - with_w) > 0.1); /* the w terms matter at w = 0.2 m/s */
    ap_scalar_t first = AP_C(0.0);
    for (int i = 0; i < 3; ++i) {
        const double w = (i == 0) ? 0.0 : ((i == 1) ? 0.2 : -0.3);
        ap_depth_switched_state_t st;
        ap_depth_output_t out;
        ap_depth_switched_init(&p, &st);
        const ap_depth_input_t in = depth_in(z, z_d, th, q, w, u);
        ap_depth_switched_step(&p, &st, &in, &out, ap_s(0.01));
        CHECK_CLOSE(ap_d(out.delta_s), want, AP_TOL(DELTA_S) + 1e-15);
        if (i == 0) {
            first = out.delta_s;
        }
        CHECK(out.delta_s == first);
    }
    ap_depth_switched_state_t st;
    ap_depth_output_t out;
    ap_depth_switched_init(&p, &st);
    const ap_depth_input_t bad = depth_in(z, z_d, th, q, (double)NAN, u);
    ap_depth_switched_step(&p, &st, &bad, &out, ap_s(0.01));
    CHECK(st.nan_count == 1U); /* w is still checked finite */
}

static void test_switching(void)
{
    const ap_depth_switched_params_t *p = &ap_defaults_table_7_2.depth_switched;
    const double z_s = ap_d(p->z_s);
    ap_depth_switched_state_t st;
    ap_depth_output_t out;
    ap_depth_switched_init(p, &st);
    /* far below the target (z_d deeper): nose down, theta_d = -sign(z_d - z) theta_bar */
    ap_depth_input_t in = depth_in(0.0, 5.0, 0.0, 0.0, 0.0, 1.54);
    ap_depth_switched_step(p, &st, &in, &out, ap_s(0.01));
    CHECK(out.mode == AP_DEPTH_MODE_FAR && st.switch_count == 0U);
    CHECK(ap_d(out.theta_d) == -ap_d(p->theta_bar));
    /* far-mode law by hand (5.24) */
    const double th = -0.3, q = 0.01;
    in = depth_in(0.0, 5.0, th, q, 0.0, 1.54);
    ap_depth_switched_step(p, &st, &in, &out, ap_s(0.01));
    const double x1 = th - -0.3490658503988659;
    const double want = (-1.0 * 2.0 * x1 - f_q_py(th, 0.0, q) - 3.0 * q) / -1.6733365540764675;
    CHECK_CLOSE(ap_d(out.delta_s), want, AP_TOL(DELTA_S) + 1e-15);
    CHECK(!out.saturated);
    /* inside z_s: near, one switch */
    in = depth_in(5.0 - 0.9 * z_s, 5.0, 0.0, 0.0, 0.0, 1.54);
    ap_depth_switched_step(p, &st, &in, &out, ap_s(0.01));
    CHECK(out.mode == AP_DEPTH_MODE_NEAR && st.switch_count == 1U);
    /* between z_s and z_s + z_hyst: stays near (hysteresis) */
    in = depth_in(5.0 - (z_s + 0.1), 5.0, 0.0, 0.0, 0.0, 1.54);
    ap_depth_switched_step(p, &st, &in, &out, ap_s(0.01));
    CHECK(out.mode == AP_DEPTH_MODE_NEAR && st.switch_count == 1U);
    /* beyond it: far again, deeper than the target: nose up */
    in = depth_in(5.0 + (z_s + 0.3), 5.0, 0.0, 0.0, 0.0, 1.54);
    ap_depth_switched_step(p, &st, &in, &out, ap_s(0.01));
    CHECK(out.mode == AP_DEPTH_MODE_FAR && st.switch_count == 2U);
    CHECK(ap_d(out.theta_d) == ap_d(p->theta_bar));
    /* reset: the mode is chosen afresh, the switch count kept */
    ap_depth_switched_reset(&st);
    CHECK(st.mode == AP_DEPTH_MODE_UNSET && st.switch_count == 2U);
}

static void test_floor_schedule_limits_nan(void)
{
    ap_depth_switched_params_t p = ap_defaults_table_7_2.depth_switched;
    ap_depth_switched_state_t st;
    ap_depth_output_t out;
    ap_depth_output_t ref;
    ap_depth_switched_init(&p, &st);
    /* u = 0 and u < 0 divide by u_min, never by zero */
    ap_depth_input_t in = depth_in(0.5, 0.0, 0.0, 0.0, 0.0, 0.0);
    ap_depth_switched_step(&p, &st, &in, &ref, ap_s(0.01));
    in.u = ap_s(-1.0);
    ap_depth_switched_step(&p, &st, &in, &out, ap_s(0.01));
    CHECK(ap_is_finite(out.delta_s) && out.delta_s == ref.delta_s);
    CHECK_CLOSE(ap_d(ref.theta_d), 0.4 * 0.5 / 0.3, AP_TOL(THETA_D));
    /* schedule: the model at u / u0; at u = u0 it is the design model */
    p.schedule = true;
    ap_depth_switched_init(&p, &st);
    in = depth_in(4.5, 5.0, 0.02, -0.01, 0.03, 1.54);
    ap_depth_switched_step(&p, &st, &in, &out, ap_s(0.01));
    p.schedule = false;
    ap_depth_switched_init(&p, &st);
    ap_depth_switched_step(&p, &st, &in, &ref, ap_s(0.01));
    CHECK_CLOSE(ap_d(out.delta_s), ap_d(ref.delta_s), 2.0 * AP_TOL(DELTA_S) + 1e-15);
    /* at twice the speed b_q is four times larger: smaller fins */
    p.schedule = true;
    ap_pitch_model_t m2;
    ap_pitch_model_at(&p.model, ap_s(2.0), &m2);
    CHECK_CLOSE(ap_d(m2.b_q), 4.0 * -1.6733365540764675, 4.0 * AP_TOL(DELTA_S) + 1e-15);
    CHECK_CLOSE(ap_d(m2.w), 2.0 * 4.593327615693591, 4.0 * AP_TOL(DELTA_S) + 1e-15);
    CHECK(m2.q_abs_q == p.model.q_abs_q);
    /* limits */
    p.schedule = false;
    ap_depth_switched_init(&p, &st);
    in = depth_in(0.0, 0.5, 0.5, 0.5, 0.0, 1.54);
    ap_depth_switched_step(&p, &st, &in, &out, ap_s(0.01));
    CHECK(out.saturated && fabs(ap_d(out.delta_s)) == ap_d(p.delta_max));
    /* non-finite w counts here (the switched law reads it), the last output is held */
    const ap_scalar_t held = out.delta_s;
    in.w = ap_s((double)NAN);
    ap_depth_switched_step(&p, &st, &in, &out, ap_s(0.01));
    CHECK(out.delta_s == held && !out.saturated && st.nan_count == 1U);
    CHECK(out.mode == AP_DEPTH_MODE_NEAR);
    /* before the first good step the held mode reads 0 */
    ap_depth_switched_init(&p, &st);
    ap_depth_switched_step(&p, &st, &in, &out, ap_s(0.01));
    CHECK(out.mode == 0 && ap_d(out.delta_s) == 0.0 && st.mode == AP_DEPTH_MODE_UNSET);
}

int main(int argc, char **argv)
{
    test_zero_and_golden();
    test_thesis_f_q();
    test_switching();
    test_floor_schedule_limits_nan();
    ap_replay_depth(ap_test_vectors_dir(argc, argv), "table_7_2", true);
    return ap_test_done("depth_switched");
}
