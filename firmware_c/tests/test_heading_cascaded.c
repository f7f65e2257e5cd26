/* test_heading_cascaded.c - cascaded heading: zero case, golden values (by hand and the
 * recorded alternatives mission), the rate limit, limits, non-finite input. */
#include <math.h>

#include "ap_test.h"

static ap_heading_input_t heading_in(double psi, double psi_d, double v, double r)
{
    const ap_heading_input_t in = {ap_s(psi), ap_s(psi_d), ap_s(0.0), ap_s(v), ap_s(r)};
    return in;
}

static double f_r_py(const ap_lateral_model_t *m, double v, double r)
{
    return ap_d(m->fr_v) * v + ap_d(m->fr_r) * r + ap_d(m->fr_vv) * v * fabs(v) +
           ap_d(m->fr_rr) * r * fabs(r);
}

static void test_cases(void)
{
    const ap_heading_cascaded_params_t *p = &ap_defaults_table_7_2.heading_cascaded;
    ap_heading_cascaded_state_t st;
    ap_heading_output_t out;
    ap_heading_cascaded_init(p, &st);
    ap_heading_input_t in = heading_in(0.0, 0.0, 0.0, 0.0);
    ap_heading_cascaded_step(p, &st, &in, &out, ap_s(0.01));
    CHECK(ap_d(out.delta_r) == 0.0 && ap_d(out.sigma) == 0.0 && !out.saturated);
    /* (6.7) by hand, rate command not saturated: r_d_dot = -K_psi r */
    const double psi = 0.1, v = 0.01, r = 0.02;
    in = heading_in(psi, 0.0, v, r);
    ap_heading_cascaded_step(p, &st, &in, &out, ap_s(0.01));
    const double r_d = 0.5 * (0.0 - psi);
    const double want = (-f_r_py(&p->model, v, r) + 0.5 * (0.0 - r) - 2.0 * (r - r_d)) /
                        ap_d(p->model.b_r);
    CHECK_CLOSE(ap_d(out.delta_r), want, AP_TOL(DELTA_R));
    CHECK_CLOSE(ap_d(out.sigma), r - r_d, AP_TOL(SIGMA));
    /* rate command saturated at r_max: r_d_dot = 0 */
    in = heading_in(1.0, 0.0, 0.0, 0.0);
    ap_heading_cascaded_step(p, &st, &in, &out, ap_s(0.01));
    const double r_max = ap_d(p->r_max);
    const double want2 = (-0.0 + 0.0 - 2.0 * (0.0 + r_max)) / ap_d(p->model.b_r);
    CHECK_CLOSE(ap_d(out.delta_r), want2, AP_TOL(DELTA_R));
    CHECK_CLOSE(ap_d(out.sigma), r_max, AP_TOL(SIGMA));
    /* a large yaw rate saturates the rudder */
    in = heading_in(0.0, 0.0, 0.0, 0.5);
    ap_heading_cascaded_step(p, &st, &in, &out, ap_s(0.01));
    CHECK(out.saturated && fabs(ap_d(out.delta_r)) == ap_d(p->delta_max));
    const ap_scalar_t held = out.delta_r;
    in.psi = ap_s((double)NAN);
    ap_heading_cascaded_step(p, &st, &in, &out, ap_s(0.01));
    CHECK(out.delta_r == held && st.nan_count == 1U && !out.saturated);
}

int main(int argc, char **argv)
{
    test_cases();
    ap_replay_heading(ap_test_vectors_dir(argc, argv), "table_7_2_alternatives", false);
    return ap_test_done("heading_cascaded");
}
