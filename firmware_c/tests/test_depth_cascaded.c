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

static void replay(const char *dir)
{
    ap_vectors_t v;
    ap_params_t p;
    ap_depth_cascaded_state_t st;
    ap_err_t e;
    ap_err_t et;
    ap_vectors_load(&v, dir, "table_7_2_alternatives");
    ap_params_for(&v, &p);
    ap_depth_cascaded_init(&p.depth_cascaded, &st);
    ap_err_init(&e, "depth_cascaded delta_s (rad)", AP_TOL(DELTA_S));
    ap_err_init(&et, "depth_cascaded theta_d (rad)", AP_TOL(THETA_D));
    for (size_t k = 0U; k < v.rows; ++k) {
        const ap_depth_input_t in = {
            ap_s(ap_vectors_at(&v, k, ap_vectors_col(&v, "z"))),
            ap_s(ap_vectors_at(&v, k, ap_vectors_col(&v, "depth_ref"))),
            ap_s(ap_vectors_at(&v, k, ap_vectors_col(&v, "theta"))),
            ap_s(ap_vectors_at(&v, k, ap_vectors_col(&v, "q"))),
            ap_s(ap_vectors_at(&v, k, ap_vectors_col(&v, "w"))),
            ap_s(ap_vectors_at(&v, k, ap_vectors_col(&v, "u"))),
            ap_vectors_flag(&v, k, "lim_delta_s_up") != 0,
            ap_vectors_flag(&v, k, "lim_delta_s_down") != 0};
        ap_depth_output_t out;
        ap_depth_cascaded_step(&p.depth_cascaded, &st, &in, &out, p.dt);
        ap_err_add(&e, k, ap_d(out.delta_s), ap_vectors_at(&v, k, ap_vectors_col(&v, "delta_s")));
        ap_err_add(&et, k, ap_d(out.theta_d), ap_vectors_at(&v, k, ap_vectors_col(&v, "theta_d")));
    }
    ap_err_check(&e);
    ap_err_check(&et);
    ap_vectors_free(&v);
}

int main(int argc, char **argv)
{
    test_cases();
    replay(ap_test_vectors_dir(argc, argv));
    return ap_test_done("depth_cascaded");
}
