/* test_roll.c - roll backstepping: zero case, golden values, limits, non-finite input. */
#include <math.h>

#include "ap_test.h"

static void test_zero_golden_limits(void)
{
    const ap_roll_params_t *p = &ap_defaults_table_7_2.roll;
    ap_roll_state_t st;
    ap_roll_output_t out;
    ap_roll_init(p, &st);
    ap_roll_input_t in = {ap_s(0.0), ap_s(0.0)};
    ap_roll_step(p, &st, &in, &out, ap_s(0.01));
    CHECK(ap_d(out.k_prop_nm) == 0.0 && !out.saturated);
    /* (4.20) by hand */
    const double phi = 0.05;
    const double pr = -0.1;
    in.phi = ap_s(phi);
    in.p = ap_s(pr);
    ap_roll_step(p, &st, &in, &out, ap_s(0.01));
    const double f_p = -3.463835004572695 * sin(phi) + -0.07683751119282806 * pr * fabs(pr);
    const double want = (-2.0 * pr - f_p - 4.0 * (pr + 2.0 * phi)) / 0.5910577784063705;
    CHECK_CLOSE(ap_d(out.k_prop_nm), want, AP_TOL(K_PROP));
    CHECK(!out.saturated);
    /* odd: K(-phi, -p) = -K(phi, p) */
    in.phi = ap_s(-phi);
    in.p = ap_s(-pr);
    ap_roll_step(p, &st, &in, &out, ap_s(0.01));
    CHECK_CLOSE(ap_d(out.k_prop_nm), -want, AP_TOL(K_PROP));
    in.phi = ap_s(0.5);
    ap_roll_step(p, &st, &in, &out, ap_s(0.01));
    CHECK(out.saturated && ap_d(out.k_prop_nm) == -2.0);
    in.phi = ap_s(-0.5);
    ap_roll_step(p, &st, &in, &out, ap_s(0.01));
    CHECK(out.saturated && ap_d(out.k_prop_nm) == 2.0);
    in.p = ap_s((double)NAN);
    ap_roll_step(p, &st, &in, &out, ap_s(0.01));
    CHECK(ap_d(out.k_prop_nm) == 2.0 && !out.saturated && st.nan_count == 1U);
    in.p = ap_s(0.0);
    ap_roll_step(p, &st, &in, &out, ap_s((double)INFINITY));
    CHECK(st.nan_count == 2U);
}

static void replay(const char *dir, const char *name)
{
    ap_vectors_t v;
    ap_params_t p;
    ap_roll_state_t st;
    ap_err_t e;
    size_t flags = 0U;
    ap_vectors_load(&v, dir, name);
    ap_params_for(&v, &p);
    ap_roll_init(&p.roll, &st);
    ap_err_init(&e, "roll k_prop (N m)", AP_TOL(K_PROP));
    const size_t c_phi = ap_vectors_col(&v, "phi");
    const size_t c_p = ap_vectors_col(&v, "p");
    const size_t c_k = ap_vectors_col(&v, "k_prop");
    for (size_t k = 0U; k < v.rows; ++k) {
        const ap_roll_input_t in = {ap_s(ap_vectors_at(&v, k, c_phi)),
                                    ap_s(ap_vectors_at(&v, k, c_p))};
        ap_roll_output_t out;
        ap_roll_step(&p.roll, &st, &in, &out, p.dt);
        const double want = ap_vectors_at(&v, k, c_k);
        ap_err_add(&e, k, ap_d(out.k_prop_nm), want);
        flags += ap_sat_differs(out.saturated, &v, k, "sat_roll",
                                fabs(fabs(want) - 2.0) <= AP_TOL(K_PROP));
    }
    ap_replay_done(&e, flags, &v);
}

int main(int argc, char **argv)
{
    const char *dir = ap_test_vectors_dir(argc, argv);
    test_zero_golden_limits();
    replay(dir, "table_7_2");
    replay(dir, "table_7_2_alternatives");
    return ap_test_done("roll");
}
