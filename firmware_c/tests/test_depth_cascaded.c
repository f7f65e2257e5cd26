/* test_depth_cascaded.c - cascaded depth control: zero case, golden values (by hand and the
 * recorded alternatives mission), both saturations, anti-windup, non-finite input. */
#include <math.h>

#include "ap_test.h"

static ap_depth_input_t depth_in(double z, double z_d, double theta, double q)
{
    const ap_depth_input_t in = {ap_s(z),   ap_s(z_d),  ap_s(theta), ap_s(q),
                                 ap_s(0.0), ap_s(1.54), false,       false};
    return in;
}

static void test_cases(void)
{
    ap_depth_cascaded_params_t p = ap_defaults_table_7_2.depth_cascaded;
    ap_depth_cascaded_state_t st;
    ap_depth_output_t out;
    ap_depth_cascaded_init(&p, &st);
    ap_depth_input_t in = depth_in(0.0, 0.0, 0.0, 0.0);
    ap_depth_cascaded_step(&p, &st, &in, &out, ap_s(0.01));
    CHECK(ap_d(out.delta_s) == 0.0 && ap_d(out.theta_d) == 0.0 && !out.saturated);
    CHECK(out.mode == 0);
    /* (5.12), (5.13) by hand, both stages linear */
    const double kpz = ap_d(p.K_pz), ktp = ap_d(p.K_theta_p), ktd = ap_d(p.K_theta_d);
    in = depth_in(4.97, 5.0, -0.01, 0.002);
    ap_depth_cascaded_step(&p, &st, &in, &out, ap_s(0.01));
    const double theta_d = kpz * (5.0 - 4.97);
    CHECK_CLOSE(ap_d(out.theta_d), theta_d, AP_TOL(THETA_D));
    CHECK_CLOSE(ap_d(out.delta_s), ktp * (theta_d - -0.01) - ktd * 0.002, AP_TOL(DELTA_S));
    CHECK(!out.saturated);
    /* the outer stage saturates: theta_d = -theta_max, saturated */
    in = depth_in(0.0, 5.0, -0.35, 0.0);
    ap_depth_cascaded_step(&p, &st, &in, &out, ap_s(0.01));
    CHECK(ap_d(out.theta_d) == -ap_d(p.theta_max) && out.saturated);
    /* the integrator (K_iz) moves only while both stages are linear */
    p.K_iz = ap_s(0.05);
    ap_depth_cascaded_init(&p, &st);
    in = depth_in(4.97, 5.0, -0.01, 0.0);
    ap_depth_cascaded_step(&p, &st, &in, &out, ap_s(0.01));
    CHECK(!out.saturated);
    CHECK_CLOSE(ap_host_integ_to_double(st.integ_ez), (5.0 - 4.97) * 0.01,
                1e-15 + ap_lsb() * 0.02);
    in = depth_in(0.0, 5.0, 0.0, 0.0);
    ap_depth_cascaded_step(&p, &st, &in, &out, ap_s(0.01));
    CHECK(out.saturated);
    CHECK_CLOSE(ap_host_integ_to_double(st.integ_ez), (5.0 - 4.97) * 0.01,
                1e-15 + ap_lsb() * 0.02);
    /* linear, but the measured stern plane cannot follow (either way): held too */
    for (int i = 0; i < 2; ++i) {
        in = depth_in(4.97, 5.0, -0.01, 0.0);
        in.limited_up = i == 0;
        in.limited_down = i == 1;
        ap_depth_cascaded_step(&p, &st, &in, &out, ap_s(0.01));
        CHECK(!out.saturated);
        CHECK_CLOSE(ap_host_integ_to_double(st.integ_ez), (5.0 - 4.97) * 0.01,
                    1e-15 + ap_lsb() * 0.02);
    }
    /* non-finite z counts; w and u are not read by this law */
    const ap_scalar_t held = out.delta_s;
    in.z = ap_s((double)NAN);
    ap_depth_cascaded_step(&p, &st, &in, &out, ap_s(0.01));
    CHECK(out.delta_s == held && st.nan_count == 1U && !out.saturated);
    in = depth_in(4.97, 5.0, 0.0, 0.0);
    in.w = ap_s((double)NAN);
    in.u = ap_s((double)NAN);
    ap_depth_cascaded_step(&p, &st, &in, &out, ap_s(0.01));
    CHECK(st.nan_count == 1U && ap_is_finite(out.delta_s));
}

int main(int argc, char **argv)
{
    test_cases();
    ap_replay_depth(ap_test_vectors_dir(argc, argv), "table_7_2_alternatives", false);
    return ap_test_done("depth_cascaded");
}
