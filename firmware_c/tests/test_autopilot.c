/* test_autopilot.c - ap_step against autopilot.Autopilot: zero case, the golden missions
 * (outputs, fins and telemetry, open loop on the recorded inputs), failsafe, restart,
 * non-finite input, params checks. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "ap_test.h"

/* row's inputs: the states and the recorded actuator feedback (has_measured) */
static void input_at(const ap_vectors_t *v, size_t row, ap_input_t *in)
{
    static const char *const names[AP_N_STATES] = {"x", "y", "z", "phi", "theta", "psi",
                                                   "u", "v", "w", "p", "q", "r"};
    static const char *const fb[AP_N_GAMMA] = {"fb_x_prop", "fb_k_prop", "fb_delta_s",
                                                "fb_delta_r"};
    in->t_s = ap_s(ap_vectors_at(v, row, ap_vectors_col(v, "t_s")));
    for (uint32_t i = 0U; i < AP_N_STATES; ++i) {
        in->state[i] = ap_s(ap_vectors_at(v, row, ap_vectors_col(v, names[i])));
    }
    in->has_measured = true;
    for (uint32_t i = 0U; i < AP_N_GAMMA; ++i) {
        in->measured[i] = ap_s(ap_vectors_at(v, row, ap_vectors_col(v, fb[i])));
    }
}

static void zeros(ap_input_t *in, double t_s)
{
    memset(in, 0, sizeof(*in));
    in->t_s = ap_s(t_s);
    for (uint32_t i = 0U; i < AP_N_STATES; ++i) {
        in->state[i] = ap_s(0.0);
    }
}

/* ap_init and an input of zeros at t = 0 */
static void start(const ap_params_t *p, ap_state_t *st, ap_input_t *in)
{
    ap_init(p, st);
    zeros(in, 0.0);
}

static void test_zero_case(void)
{
    const ap_params_t *p = &ap_defaults_table_7_2;
    ap_state_t st;
    ap_input_t in;
    ap_output_t out;
    CHECK(ap_params_check(p) == AP_OK);
    ap_init(p, &st);
    CHECK(st.mode == AP_MODE_INIT && st.ticks == 0U && ap_nan_count(p, &st) == 0U);
    zeros(&in, 0.0);
    ap_step(p, &st, &in, &out);
    /* at rest the ramp asks for a gentle push forward (tests/test_autopilot.py), nothing else */
    const double want = (0.25 + (1.0 * 0.0025)) / 0.03180522967642544;
    CHECK_CLOSE(ap_d(out.x_prop_n), want, 4.0 * AP_TOL(X_PROP) + 1e-12);
    CHECK(ap_d(out.k_prop_nm) == 0.0 && ap_d(out.delta_s) == 0.0 && ap_d(out.delta_r) == 0.0);
    CHECK(st.mode == AP_MODE_RUNNING && st.ticks == 1U);
    CHECK(ap_d(out.fins.upper_rudder_rad) == 0.0 && ap_d(out.fins.stbd_stern_rad) == 0.0);
}

typedef struct {
    ap_err_t x_prop, k_prop, delta_s, delta_r, u_ref, u_ref_dot, depth_ref, psi_ref, theta_d,
        sigma;
} mission_errors_t;

static bool near_limit(double py, double limit, double tol)
{
    return fabs(fabs(py) - limit) <= tol;
}

static void test_mission(const char *dir, const char *name)
{
    ap_vectors_t v;
    ap_params_t p;
    ap_state_t st;
    ap_input_t in;
    ap_output_t out;
    mission_errors_t e;
    size_t flag_mismatch = 0U;
    size_t fin_mismatch = 0U;
    size_t sat_unexplained = 0U;
    size_t lim_mismatch = 0U;
    size_t lim_count = 0U;
    ap_vectors_load(&v, dir, name);
    ap_params_for(&v, &p);
    CHECK(ap_params_check(&p) == AP_OK);
    ap_init(&p, &st);
    ap_err_init(&e.x_prop, "x_prop (N)", AP_TOL(X_PROP));
    ap_err_init(&e.k_prop, "k_prop (N m)", AP_TOL(K_PROP));
    ap_err_init(&e.delta_s, "delta_s (rad)", AP_TOL(DELTA_S));
    ap_err_init(&e.delta_r, "delta_r (rad)", AP_TOL(DELTA_R));
    ap_err_init(&e.u_ref, "telemetry u_ref (m/s)", AP_TOL(U_REF));
    ap_err_init(&e.u_ref_dot, "telemetry u_ref_dot (m/s^2)", AP_TOL(U_REF_DOT));
    ap_err_init(&e.depth_ref, "telemetry depth_ref (m)", AP_TOL(DEPTH_REF));
    ap_err_init(&e.psi_ref, "telemetry psi_ref (rad)", AP_TOL(PSI_REF));
    ap_err_init(&e.theta_d, "telemetry theta_d (rad)", AP_TOL(THETA_D));
    ap_err_init(&e.sigma, "telemetry sigma", AP_TOL(SIGMA));
    const size_t c_out = ap_vectors_col(&v, "x_prop");
    const size_t c_tm = ap_vectors_col(&v, "u_ref");
    for (size_t k = 0U; k < v.rows; ++k) {
        input_at(&v, k, &in);
        ap_step(&p, &st, &in, &out);
        const ap_telemetry_t *tm = &st.telemetry;
        const double py[4] = {ap_vectors_at(&v, k, c_out), ap_vectors_at(&v, k, c_out + 1U),
                              ap_vectors_at(&v, k, c_out + 2U), ap_vectors_at(&v, k, c_out + 3U)};
        ap_err_add(&e.x_prop, k, ap_d(out.x_prop_n), py[0]);
        ap_err_add(&e.k_prop, k, ap_d(out.k_prop_nm), py[1]);
        ap_err_add(&e.delta_s, k, ap_d(out.delta_s), py[2]);
        ap_err_add(&e.delta_r, k, ap_d(out.delta_r), py[3]);
        ap_err_add(&e.u_ref, k, ap_d(tm->u_ref), ap_vectors_at(&v, k, c_tm));
        ap_err_add(&e.u_ref_dot, k, ap_d(tm->u_ref_dot), ap_vectors_at(&v, k, c_tm + 1U));
        ap_err_add(&e.depth_ref, k, ap_d(tm->depth_ref), ap_vectors_at(&v, k, c_tm + 2U));
        ap_err_add(&e.psi_ref, k, ap_d(tm->psi_ref), ap_vectors_at(&v, k, c_tm + 3U));
        ap_err_add(&e.theta_d, k, ap_d(tm->theta_d), ap_vectors_at(&v, k, c_tm + 4U));
        ap_err_add(&e.sigma, k, ap_d(tm->sigma), ap_vectors_at(&v, k, c_tm + 5U));
        if ((int32_t)tm->segment != ap_vectors_flag(&v, k, "segment") ||
            tm->depth_mode != ap_vectors_flag(&v, k, "depth_mode")) {
            flag_mismatch++;
        }
        /* a saturation flag may differ only where Python's output sits at its limit
         * within the tolerance (the build's rounding decides which side it lands on) */
        const bool sat[4] = {tm->saturated_surge, tm->saturated_roll, tm->saturated_depth,
                             tm->saturated_heading};
        const char *const sat_names[4] = {"sat_surge", "sat_roll", "sat_depth", "sat_heading"};
        const double limits[4] = {(py[0] > 0.0) ? ap_d(p.surge_fl.x_prop_max_n)
                                                : -ap_d(p.surge_fl.x_prop_min_n),
                                  ap_d(p.roll.k_prop_max_nm), ap_d(p.depth_switched.delta_max),
                                  ap_d(p.heading_sims.delta_max)};
        const double tols[4] = {AP_TOL(X_PROP), AP_TOL(K_PROP), AP_TOL(DELTA_S),
                                AP_TOL(DELTA_R)};
        for (uint32_t i = 0U; i < 4U; ++i) {
            if ((sat[i] ? 1 : 0) != ap_vectors_flag(&v, k, sat_names[i])) {
                if (!near_limit(py[i], limits[i], tols[i]) || (ap_lsb() == 0.0)) {
                    sat_unexplained++;
                }
            }
        }
        /* the measured actuators' limits (from the recorded feedback) */
        const bool lim[4] = {tm->limited_x_prop_up, tm->limited_x_prop_down,
                             tm->limited_delta_s_up, tm->limited_delta_s_down};
        const char *const lim_names[4] = {"lim_x_prop_up", "lim_x_prop_down", "lim_delta_s_up",
                                          "lim_delta_s_down"};
        for (uint32_t i = 0U; i < 4U; ++i) {
            if ((lim[i] ? 1 : 0) != ap_vectors_flag(&v, k, lim_names[i])) {
                lim_mismatch++;
            }
            lim_count += lim[i] ? 1U : 0U;
        }
        if (out.fins.upper_rudder_rad != out.delta_r || out.fins.lower_rudder_rad != out.delta_r ||
            out.fins.port_stern_rad != out.delta_s || out.fins.stbd_stern_rad != out.delta_s) {
            fin_mismatch++;
        }
    }
    printf("%s: %zu ticks\n", name, v.rows);
    ap_err_check(&e.x_prop);
    ap_err_check(&e.k_prop);
    ap_err_check(&e.delta_s);
    ap_err_check(&e.delta_r);
    ap_err_check(&e.u_ref);
    ap_err_check(&e.u_ref_dot);
    ap_err_check(&e.depth_ref);
    ap_err_check(&e.psi_ref);
    ap_err_check(&e.theta_d);
    ap_err_check(&e.sigma);
    printf("  segment/depth_mode mismatches %zu, unexplained saturation flags %zu\n",
           flag_mismatch, sat_unexplained);
    CHECK(flag_mismatch == 0U);
    CHECK(sat_unexplained == 0U);
    CHECK(fin_mismatch == 0U);
    printf("  measured-actuator limits %zu, differing from Python's %zu\n", lim_count,
           lim_mismatch);
    CHECK(lim_count > 0U); /* the feedback path is exercised */
    CHECK(lim_mismatch == 0U);
    CHECK(ap_nan_count(&p, &st) == 0U && st.restarts == 0U && st.ticks == (uint32_t)v.rows);
    ap_vectors_free(&v);
}

static void test_failsafe(void)
{
    const ap_params_t *p = &ap_defaults_table_7_2;
    ap_state_t st;
    ap_input_t in;
    ap_output_t out;
    start(p, &st, &in);
    in.state[AP_Z] = ap_s(3.0);
    in.state[AP_U] = ap_s(1.5);
    ap_step(p, &st, &in, &out);
    CHECK(ap_d(out.x_prop_n) != 0.0 && ap_d(out.delta_s) != 0.0);
    ap_enter_failsafe(&st, AP_FAILSAFE_SENSOR_TIMEOUT);
    in.t_s = ap_s(0.01);
    ap_step(p, &st, &in, &out);
    CHECK(st.mode == AP_MODE_FAILSAFE && st.failsafe_cause == AP_FAILSAFE_SENSOR_TIMEOUT);
    CHECK(ap_d(out.x_prop_n) == 0.0 && ap_d(out.k_prop_nm) == 0.0 && ap_d(out.delta_s) == 0.0 &&
          ap_d(out.delta_r) == 0.0);
    CHECK(ap_d(out.fins.upper_rudder_rad) == 0.0 && ap_d(out.fins.lower_rudder_rad) == 0.0 &&
          ap_d(out.fins.port_stern_rad) == 0.0 && ap_d(out.fins.stbd_stern_rad) == 0.0);
    CHECK(ap_d(st.telemetry.gamma[0]) == 0.0 && ap_d(st.telemetry.gamma[2]) == 0.0);
    CHECK(st.ticks == 1U); /* a failsafe tick is not a control tick */
    ap_clear_failsafe(&st);
    CHECK(st.mode == AP_MODE_INIT && st.failsafe_cause == AP_FAILSAFE_NONE);
    ap_clear_failsafe(&st); /* not in failsafe: nothing happens */
    CHECK(st.mode == AP_MODE_INIT);
    in.t_s = ap_s(0.02);
    ap_step(p, &st, &in, &out);
    CHECK(st.mode == AP_MODE_RUNNING && ap_d(out.delta_s) != 0.0);
}

static void test_restart(void)
{
    const ap_params_t *p = &ap_defaults_table_7_2;
    ap_state_t st;
    ap_input_t in;
    ap_output_t out;
    start(p, &st, &in);
    in.state[AP_U] = ap_s(1.0);
    for (int k = 0; k < 10; ++k) {
        in.t_s = ap_s(0.01 * (double)k);
        ap_step(p, &st, &in, &out);
    }
    CHECK(ap_d(ap_integ_value(st.surge_fl.integ_e_u)) != 0.0);
    in.t_s = ap_s(0.0);
    ap_step(p, &st, &in, &out);
    CHECK(st.restarts == 1U && st.ticks == 11U);
    /* one step of e_u = -(ramp step) since the reset (tests/test_autopilot.py) */
    CHECK_CLOSE(ap_host_integ_to_double(st.surge_fl.integ_e_u), -0.25 * 0.01 * 0.01,
                2.0 * ap_lsb() * 0.01 + 1e-18);
    /* equal times are not a restart */
    ap_step(p, &st, &in, &out);
    CHECK(st.restarts == 1U);
    /* a non-finite time never is either, and flies the last segment's references */
#if defined(AP_SCALAR_FIXED)
    in.t_s = AP_FIX_NAN;
#else
    in.t_s = (ap_scalar_t)NAN;
#endif
    ap_step(p, &st, &in, &out);
    CHECK(st.restarts == 1U && st.telemetry.segment == p->schedule.count - 1U);
}

static void test_nonfinite_state(void)
{
    const ap_params_t *p = &ap_defaults_table_7_2;
    ap_state_t st;
    ap_input_t in;
    ap_output_t first;
    ap_output_t second;
    start(p, &st, &in);
    in.state[AP_U] = ap_s(1.0);
    in.state[AP_PSI] = ap_s(0.3);
    ap_step(p, &st, &in, &first);
    in.t_s = ap_s(0.01);
    in.state[AP_PSI] = ap_s((double)NAN);
    ap_step(p, &st, &in, &second);
    CHECK(second.delta_r == first.delta_r); /* heading held */
    CHECK(ap_nan_count(p, &st) == 1U && st.heading_sims.nan_count == 1U);
    CHECK(ap_is_finite(second.x_prop_n) && ap_is_finite(second.delta_s));
    /* u non-finite: surge and depth both count it; the first tick's ramp starts from 0 */
    start(p, &st, &in);
    in.state[AP_U] = ap_s((double)INFINITY);
    ap_step(p, &st, &in, &first);
    CHECK(st.surge_fl.nan_count == 1U && st.depth_switched.nan_count == 1U);
    CHECK(ap_d(first.x_prop_n) == 0.0 && ap_d(ap_integ_value(st.u_ref)) > 0.0);
    CHECK(ap_nan_count(p, &st) == 2U);
}

static void test_params_check(void)
{
    ap_params_t p = ap_defaults_table_7_2;
    CHECK(ap_params_check(&p) == AP_OK);
    p.schedule.count = 0U;
    CHECK(ap_params_check(&p) == AP_ERR_SCHEDULE_COUNT);
    p.schedule.count = AP_MAX_SEGMENTS + 1U;
    CHECK(ap_params_check(&p) == AP_ERR_SCHEDULE_COUNT);
    p = ap_defaults_table_7_2;
    p.schedule.segments[1].t0_s = ap_s(-1.0);
    CHECK(ap_params_check(&p) == AP_ERR_SCHEDULE_ORDER);
    p = ap_defaults_table_7_2;
    p.schedule.segments[2].depth_m = ap_s((double)NAN);
    CHECK(ap_params_check(&p) == AP_ERR_SCHEDULE_NONFINITE);
    p = ap_defaults_table_7_2;
    p.dt = ap_s(0.0);
    CHECK(ap_params_check(&p) == AP_ERR_DT);
    p = ap_defaults_table_7_2;
    p.u_ref_step_max = ap_integ_zero();
    CHECK(ap_params_check(&p) == AP_ERR_ACCEL);
    p = ap_defaults_table_7_2;
    p.depth = 7;
    CHECK(ap_params_check(&p) == AP_ERR_CHOICE);
    /* the generated ranges of the parameter table (ap_registry.h) */
    p = ap_defaults_table_7_2;
    CHECK(ap_params_out_of_range(&p) == -1);
    p.depth_switched.mu1 = ap_s(0.0);
    CHECK(ap_params_check(&p) == AP_ERR_RANGE);
    CHECK(ap_params_out_of_range(&p) == AP_PARAM_DEPTH_MU1);
    p = ap_defaults_table_7_2;
    p.depth_switched.mu1 = AP_PARAM_DEPTH_MU1_MIN; /* the bounds are inside */
    p.heading_cascaded.r_max = AP_PARAM_HDG_PID_R_MAX_MAX;
    CHECK(ap_params_out_of_range(&p) == -1);
    p.heading_cascaded.r_max = ap_s(2.0); /* > 90 deg/s */
    CHECK(ap_params_out_of_range(&p) == AP_PARAM_HDG_PID_R_MAX);
    p = ap_defaults_table_7_2;
    p.roll.lam = ap_s((double)NAN); /* AP_FIX_NAN in Q16.16 */
    CHECK(ap_params_out_of_range(&p) == AP_PARAM_ROLL_LAMBDA);
    p = ap_defaults_table_7_2;
    p.dt = ap_s(2.0); /* 0.5 Hz */
    CHECK(ap_params_check(&p) == AP_ERR_RANGE);
    CHECK(ap_params_out_of_range(&p) == AP_PARAM_AP_RATE_HZ);
    p = ap_defaults_table_7_2;
    p.surge = AP_SURGE_P;
    p.heading = AP_HEADING_CASCADED;
    CHECK(ap_params_choices_known(&p) && (ap_params_check(&p) == AP_OK));
    p.heading = AP_HEADING_CASCADED + 1;
    CHECK(!ap_params_choices_known(&p));
}

/* tests/test_feedback.py's surge runs: 0.5 m/s held while the ramp climbs; mode 0 no
 * feedback, 1 NaN feedback, 2 the thrust at its limit, 3 2 N behind the command, 4 0.5 N behind,
 * 5 2 N ahead. Returns the FL integrator after 20 ticks; *held: it did not move after tick 1. */
static double surge_run(int mode, bool *held)
{
    const ap_params_t *p = &ap_defaults_table_7_2;
    ap_state_t st;
    ap_input_t in;
    ap_output_t out;
    memset(&out, 0, sizeof(out));
    start(p, &st, &in);
    in.state[AP_U] = ap_s(0.5);
    double after_first = 0.0;
    for (int k = 0; k < 20; ++k) {
        in.t_s = ap_s(0.01 * (double)k);
        in.has_measured = (k > 0) && (mode > 0);
        const double c = ap_d(out.x_prop_n);
        const double x = (mode == 1)   ? (double)NAN
                         : (mode == 2) ? 20.0
                         : (mode == 3) ? (c - 2.0)
                         : (mode == 4) ? (c - 0.5)
                                       : (c + 2.0);
        in.measured[0] = ap_s(x);
        in.measured[1] = ap_s(0.0);
        in.measured[2] = ap_s(0.0);
        in.measured[3] = ap_s(0.0);
        ap_step(p, &st, &in, &out);
        if (k == 1) {
            after_first = ap_host_integ_to_double(st.surge_fl.integ_e_u);
        }
    }
    const double last = ap_host_integ_to_double(st.surge_fl.integ_e_u);
    *held = last == after_first;
    return last;
}

static void test_feedback(void)
{
    bool held = false;
    const double free_run = surge_run(0, &held);
    CHECK(!held && free_run < 0.0);
    CHECK(surge_run(1, &held) == free_run && !held); /* NaN: no feedback, bit for bit */
    CHECK(surge_run(4, &held) == free_run);          /* within the threshold */
    CHECK(surge_run(5, &held) == free_run);          /* ahead: cannot fall; pushed up */
    (void)surge_run(2, &held);
    CHECK(held); /* at its limit */
    (void)surge_run(3, &held);
    CHECK(held); /* lagging */
}

int main(int argc, char **argv)
{
    const char *dir = ap_test_vectors_dir(argc, argv);
    test_zero_case();
    test_feedback();
    test_mission(dir, "table_7_2");
    test_mission(dir, "table_7_2_alternatives");
    test_failsafe();
    test_restart();
    test_nonfinite_state();
    test_params_check();
    return ap_test_done("autopilot");
}
