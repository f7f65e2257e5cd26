/* test_surge.c - surge P and feedback linearization: zero case, golden values (by hand and
 * the recorded missions), limits, anti-windup, non-finite input. */
#include <math.h>
#include <stdio.h>

#include "ap_test.h"

static double col(const ap_vectors_t *v, size_t row, const char *name)
{
    return ap_vectors_at(v, row, ap_vectors_col(v, name));
}

static ap_surge_input_t surge_in(double u_d, double u_d_dot, double u)
{
    const ap_surge_input_t in = {ap_s(u_d), ap_s(u_d_dot), ap_s(u), false, false};
    return in;
}

static void test_fl_zero_and_golden(void)
{
    const ap_surge_fl_params_t *p = &ap_defaults_table_7_2.surge_fl;
    ap_surge_fl_state_t st;
    ap_surge_output_t out;
    ap_surge_fl_init(p, &st);
    ap_surge_input_t in = surge_in(0.0, 0.0, 0.0);
    ap_surge_fl_step(p, &st, &in, &out, ap_s(0.01));
    CHECK(ap_d(out.x_prop_n) == 0.0 && !out.saturated);
    CHECK(ap_d(ap_integ_value(st.integ_e_u)) == 0.0 && st.nan_count == 0U);
    /* (4.8) by hand: X = (1/b)(-f(u) + ud_dot - Kp e - Ki I), I = -0.3 */
    st.integ_e_u = ap_host_integ_from_double(-0.3);
    const double u = 1.4;
    const double ud = 1.5;
    const double udd = 0.05;
    in = surge_in(ud, udd, u);
    ap_surge_fl_step(p, &st, &in, &out, ap_s(0.01));
    const double e = u - ud;
    const double f_uu = -0.05152447207580922;
    const double b_u = 0.03180522967642544;
    const double want = (-(f_uu * u * u) + udd - 1.0 * e - 0.25 * -0.3) / b_u;
    CHECK_CLOSE(ap_d(out.x_prop_n), want, AP_TOL(X_PROP));
    /* one exact step of e_u dt (of the represented e_u and dt) */
    CHECK_CLOSE(ap_host_integ_to_double(st.integ_e_u),
                -0.3 + (ap_d(ap_s(u)) - ap_d(ap_s(ud))) * ap_d(ap_s(0.01)), 1e-9);
}

static void test_fl_limits_and_windup(void)
{
    const ap_surge_fl_params_t *p = &ap_defaults_table_7_2.surge_fl;
    ap_surge_fl_state_t st;
    ap_surge_output_t out;
    ap_surge_fl_init(p, &st);
    /* far too slow: saturated high; e_u < 0 pushes further up: the integrator holds */
    ap_surge_input_t in = surge_in(3.0, 0.0, 0.0);
    ap_surge_fl_step(p, &st, &in, &out, ap_s(0.01));
    CHECK(out.saturated && ap_d(out.x_prop_n) == 20.0);
    CHECK(ap_d(ap_integ_value(st.integ_e_u)) == 0.0);
    /* saturated low (too fast): e_u > 0 pushes down: holds too */
    in = surge_in(0.0, -5.0, 3.0);
    ap_surge_fl_step(p, &st, &in, &out, ap_s(0.01));
    CHECK(out.saturated && ap_d(out.x_prop_n) == -5.0);
    CHECK(ap_d(ap_integ_value(st.integ_e_u)) == 0.0);
    /* saturated high while the error pulls back (e_u > 0): it integrates */
    in = surge_in(1.0, 5.0, 1.1);
    ap_surge_fl_step(p, &st, &in, &out, ap_s(0.01));
    CHECK(out.saturated && ap_d(out.x_prop_n) == 20.0);
    CHECK(ap_d(ap_integ_value(st.integ_e_u)) > 0.0);
    /* not saturated, but the measured thrust cannot rise (limited_up) while e_u < 0 pushes
     * up: held; limited_down only: it integrates */
    ap_surge_fl_init(p, &st);
    in = surge_in(1.0, 0.0, 0.9);
    in.limited_up = true;
    ap_surge_fl_step(p, &st, &in, &out, ap_s(0.01));
    CHECK(!out.saturated && ap_d(ap_integ_value(st.integ_e_u)) == 0.0);
    in.limited_up = false;
    in.limited_down = true;
    ap_surge_fl_step(p, &st, &in, &out, ap_s(0.01));
    CHECK(!out.saturated && ap_d(ap_integ_value(st.integ_e_u)) < 0.0);
}

static void test_fl_nonfinite(void)
{
    const ap_surge_fl_params_t *p = &ap_defaults_table_7_2.surge_fl;
    ap_surge_fl_state_t st;
    ap_surge_output_t out;
    ap_surge_fl_init(p, &st);
    ap_surge_input_t in = surge_in(1.5, 0.0, 1.0);
    ap_surge_fl_step(p, &st, &in, &out, ap_s(0.01));
    const ap_scalar_t good = out.x_prop_n;
    const double integ = ap_host_integ_to_double(st.integ_e_u);
    const double bad[4] = {(double)NAN, (double)INFINITY, -(double)INFINITY, (double)NAN};
    for (uint32_t i = 0U; i < 4U; ++i) {
        ap_surge_input_t b = in;
        ap_scalar_t dt = ap_s(0.01);
        if (i == 0U) {
            b.u = ap_s(bad[i]);
        } else if (i == 1U) {
            b.u_d = ap_s(bad[i]);
        } else if (i == 2U) {
            b.u_d_dot = ap_s(bad[i]);
        } else {
            dt = ap_s(bad[i]);
        }
        ap_surge_fl_step(p, &st, &b, &out, dt);
        CHECK(out.x_prop_n == good && !out.saturated);
    }
    CHECK(st.nan_count == 4U && ap_host_integ_to_double(st.integ_e_u) == integ);
    ap_surge_fl_reset(&st);
    CHECK(st.nan_count == 4U && ap_d(st.last_x_prop_n) == 0.0); /* reset keeps the count */
}

static void test_p(void)
{
    const ap_surge_p_params_t *p = &ap_defaults_table_7_2.surge_p;
    ap_surge_p_state_t st;
    ap_surge_output_t out;
    ap_surge_p_init(p, &st);
    ap_surge_input_t in = surge_in(0.0, 0.0, 0.0);
    ap_surge_p_step(p, &st, &in, &out, ap_s(0.01));
    CHECK(ap_d(out.x_prop_n) == 0.0 && !out.saturated);
    in = surge_in(1.54, 0.0, 1.5);
    ap_surge_p_step(p, &st, &in, &out, ap_s(0.01));
    CHECK_CLOSE(ap_d(out.x_prop_n), 60.0 * (1.54 - 1.5), AP_TOL(X_PROP));
    in = surge_in(1.54, 0.0, 0.0);
    ap_surge_p_step(p, &st, &in, &out, ap_s(0.01));
    CHECK(out.saturated && ap_d(out.x_prop_n) == 20.0);
    in = surge_in(0.0, 0.0, 1.0);
    ap_surge_p_step(p, &st, &in, &out, ap_s(0.01));
    CHECK(out.saturated && ap_d(out.x_prop_n) == -5.0);
    /* the P law does not read u_d_dot: a NaN there is not counted */
    in = surge_in(1.54, (double)NAN, 1.5);
    ap_surge_p_step(p, &st, &in, &out, ap_s(0.01));
    CHECK(st.nan_count == 0U && !out.saturated);
    in = surge_in(1.54, 0.0, (double)NAN);
    const ap_scalar_t held = st.last_x_prop_n;
    ap_surge_p_step(p, &st, &in, &out, ap_s(0.01));
    CHECK(st.nan_count == 1U && out.x_prop_n == held);
}

static void replay(const char *dir, const char *name, bool fl)
{
    ap_vectors_t v;
    ap_params_t p;
    ap_surge_fl_state_t sf;
    ap_surge_p_state_t sp;
    ap_err_t e;
    size_t flags = 0U;
    ap_vectors_load(&v, dir, name);
    ap_params_for(&v, &p);
    ap_surge_fl_init(&p.surge_fl, &sf);
    ap_surge_p_init(&p.surge_p, &sp);
    ap_err_init(&e, fl ? "surge_fl x_prop (N)" : "surge_p x_prop (N)", AP_TOL(X_PROP));
    for (size_t k = 0U; k < v.rows; ++k) {
        ap_surge_input_t in = surge_in(col(&v, k, "u_ref"), col(&v, k, "u_ref_dot"),
                                       col(&v, k, "u"));
        /* the measured thrust's limits the autopilot handed to the unit */
        in.limited_up = ap_vectors_flag(&v, k, "lim_x_prop_up") != 0;
        in.limited_down = ap_vectors_flag(&v, k, "lim_x_prop_down") != 0;
        ap_surge_output_t out;
        if (fl) {
            ap_surge_fl_step(&p.surge_fl, &sf, &in, &out, p.dt);
        } else {
            ap_surge_p_step(&p.surge_p, &sp, &in, &out, p.dt);
        }
        const double want = col(&v, k, "x_prop");
        ap_err_add(&e, k, ap_d(out.x_prop_n), want);
        flags += ap_sat_differs(out.saturated, &v, k, "sat_surge",
                                (fabs(want - 20.0) <= AP_TOL(X_PROP)) ||
                                    (fabs(want + 5.0) <= AP_TOL(X_PROP)));
    }
    ap_replay_done(&e, flags, &v);
}

int main(int argc, char **argv)
{
    const char *dir = ap_test_vectors_dir(argc, argv);
    test_fl_zero_and_golden();
    test_fl_limits_and_windup();
    test_fl_nonfinite();
    test_p();
    replay(dir, "table_7_2", true);
    replay(dir, "table_7_2_alternatives", false);
    return ap_test_done("surge");
}
