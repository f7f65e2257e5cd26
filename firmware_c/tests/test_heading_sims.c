/* test_heading_sims.c - SIMS sliding-mode heading: zero case, golden values (by hand and the
 * recorded mission), wrapping, limits, non-finite input. */
#include <math.h>

#include "ap_test.h"

static ap_heading_input_t heading_in(double psi, double psi_d, double v, double r)
{
    const ap_heading_input_t in = {ap_s(psi), ap_s(psi_d), ap_s(0.0), ap_s(v), ap_s(r)};
    return in;
}

static double sims_py(const ap_heading_sims_params_t *p, double psi, double psi_d, double v,
                      double r)
{
    const double e = fmod(psi - psi_d + AP_TEST_PI, 2.0 * AP_TEST_PI);
    const double e_psi = ((e < 0.0) ? e + 2.0 * AP_TEST_PI : e) - AP_TEST_PI;
    const double sigma = ap_d(p->h_v) * v + ap_d(p->h_r) * r + ap_d(p->h_psi) * e_psi;
    const double fv = ap_d(p->model.fv_vv) * v * fabs(v) + ap_d(p->model.fv_rr) * r * fabs(r);
    const double fr = ap_d(p->model.fr_vv) * v * fabs(v) + ap_d(p->model.fr_rr) * r * fabs(r);
    const double u_hat = -(ap_d(p->k_v) * v + ap_d(p->k_r) * r + ap_d(p->k_psi) * e_psi);
    const double u_bar = (0.0 - (ap_d(p->h_v) * fv + ap_d(p->h_r) * fr) -
                          ap_d(p->eta) * tanh(sigma / ap_d(p->phi))) / ap_d(p->h_B);
    return u_hat + u_bar;
}

static void test_cases(void)
{
    const ap_heading_sims_params_t *p = &ap_defaults_table_7_2.heading_sims;
    ap_heading_sims_state_t st;
    ap_heading_output_t out;
    ap_heading_sims_init(p, &st);
    ap_heading_input_t in = heading_in(0.0, 0.0, 0.0, 0.0);
    ap_heading_sims_step(p, &st, &in, &out, ap_s(0.01));
    CHECK(ap_d(out.delta_r) == 0.0 && ap_d(out.sigma) == 0.0 && !out.saturated);
    /* by hand, inside the boundary layer */
    in = heading_in(0.02, 0.0, 0.01, -0.005);
    ap_heading_sims_step(p, &st, &in, &out, ap_s(0.01));
    CHECK_CLOSE(ap_d(out.delta_r), sims_py(p, 0.02, 0.0, 0.01, -0.005), AP_TOL(DELTA_R));
    CHECK(!out.saturated);
    /* the heading error wraps: 179 deg to -179 deg is a 2 deg error, not 358 */
    const double a = 179.0 * AP_TEST_PI / 180.0;
    in = heading_in(a, -a, 0.0, 0.0);
    ap_heading_sims_step(p, &st, &in, &out, ap_s(0.01));
    CHECK_CLOSE(ap_d(out.sigma), ap_d(p->h_psi) * (2.0 * a - 2.0 * AP_TEST_PI), AP_TOL(SIGMA));
    CHECK_CLOSE(ap_d(out.delta_r), sims_py(p, a, -a, 0.0, 0.0), AP_TOL(DELTA_R));
    /* a big error saturates the rudder */
    in = heading_in(1.0, 0.0, 0.5, 0.0);
    ap_heading_sims_step(p, &st, &in, &out, ap_s(0.01));
    CHECK(out.saturated && fabs(ap_d(out.delta_r)) == ap_d(p->delta_max));
    const ap_scalar_t held = out.delta_r;
    in.v = ap_s((double)NAN);
    ap_heading_sims_step(p, &st, &in, &out, ap_s(0.01));
    CHECK(out.delta_r == held && ap_d(out.sigma) == 0.0 && st.nan_count == 1U);
    in = heading_in(0.0, 0.0, 0.0, 0.0);
    in.psi_d_dot = ap_s((double)INFINITY);
    ap_heading_sims_step(p, &st, &in, &out, ap_s(0.01));
    CHECK(st.nan_count == 2U);
}

int main(int argc, char **argv)
{
    test_cases();
    ap_replay_heading(ap_test_vectors_dir(argc, argv), "table_7_2", true);
    return ap_test_done("heading_sims");
}
