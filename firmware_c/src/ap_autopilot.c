/* ap_autopilot.c - one autopilot tick (autopilot/core.py Autopilot.step_values). */
#include "ap_autopilot.h"


int32_t ap_params_check(const ap_params_t *params)
{
    int32_t status = ap_schedule_check(&params->schedule);
    if (status != AP_OK) {
        /* the schedule's code */
    } else if (!(ap_is_finite(params->dt) && (params->dt > AP_C(0.0)))) {
        status = AP_ERR_DT;
    } else if (!(ap_is_finite(params->surge_accel_max_m_s2) &&
                 (params->surge_accel_max_m_s2 > AP_C(0.0)) &&
                 ap_integ_lt(ap_integ_zero(), params->u_ref_step_max))) {
        status = AP_ERR_ACCEL;
    } else if (!ap_params_choices_known(params)) {
        status = AP_ERR_CHOICE;
    } else if (ap_params_out_of_range(params) >= 0) {
        status = AP_ERR_RANGE;
    } else {
        /* usable */
    }
    return status;
}

static void clear_telemetry(ap_telemetry_t *tm)
{
    tm->t_s = AP_C(0.0);
    tm->u_ref = AP_C(0.0);
    tm->u_ref_dot = AP_C(0.0);
    tm->depth_ref = AP_C(0.0);
    tm->psi_ref = AP_C(0.0);
    tm->segment = 0U;
    tm->theta_d = AP_C(0.0);
    tm->depth_mode = 0;
    tm->sigma = AP_C(0.0);
    tm->saturated_surge = false;
    tm->saturated_roll = false;
    tm->saturated_depth = false;
    tm->saturated_heading = false;
    tm->limited_x_prop_up = false;
    tm->limited_x_prop_down = false;
    tm->limited_delta_s_up = false;
    tm->limited_delta_s_down = false;
    for (uint32_t i = 0U; i < AP_N_GAMMA; ++i) {
        tm->gamma[i] = AP_C(0.0);
    }
}

void ap_init(const ap_params_t *params, ap_state_t *state)
{
    state->failsafe_cause = AP_FAILSAFE_NONE;
    state->ticks = 0U;
    state->restarts = 0U;
    state->implausible_count = 0U;
    state->implausible_index = -1;
    ap_clear_reference(state);
    ap_surge_fl_init(&params->surge_fl, &state->surge_fl);
    ap_surge_p_init(&params->surge_p, &state->surge_p);
    ap_roll_init(&params->roll, &state->roll);
    ap_depth_switched_init(&params->depth_switched, &state->depth_switched);
    ap_depth_cascaded_init(&params->depth_cascaded, &state->depth_cascaded);
    ap_heading_sims_init(&params->heading_sims, &state->heading_sims);
    ap_heading_cascaded_init(&params->heading_cascaded, &state->heading_cascaded);
    clear_telemetry(&state->telemetry);
    ap_reset(state);
}

void ap_reset(ap_state_t *state)
{
    ap_surge_fl_reset(&state->surge_fl);
    ap_surge_p_reset(&state->surge_p);
    ap_roll_reset(&state->roll);
    ap_depth_switched_reset(&state->depth_switched);
    ap_depth_cascaded_reset(&state->depth_cascaded);
    ap_heading_sims_reset(&state->heading_sims);
    ap_heading_cascaded_reset(&state->heading_cascaded);
    state->has_t_prev = false;
    state->t_prev = AP_C(0.0);
    state->has_t_start = false;
    state->t_start = AP_C(0.0);
    state->has_prev = false;
    state->prev_t = AP_C(0.0);
    for (uint32_t i = 0U; i < AP_N_STATES; ++i) {
        state->prev[i] = AP_C(0.0);
    }
    state->has_u_ref = false;
    state->u_ref = ap_integ_zero();
    state->has_last_command = false;
    for (uint32_t i = 0U; i < AP_N_GAMMA; ++i) {
        state->last_command[i] = AP_C(0.0);
    }
    state->mode = AP_MODE_INIT;
}

void ap_enter_failsafe(ap_state_t *state, int32_t cause)
{
    state->mode = AP_MODE_FAILSAFE;
    state->failsafe_cause = cause;
}

bool ap_set_reference(ap_state_t *state, ap_scalar_t u_d, ap_scalar_t depth_d,
                      ap_scalar_t psi_d)
{
    const bool ok = ap_is_finite(u_d) && ap_is_finite(depth_d) && ap_is_finite(psi_d);
    if (ok) {
        state->reference.u_d = u_d;
        state->reference.depth_d = depth_d;
        state->reference.psi_d = psi_d;
        state->reference.segment = 0U;
        state->has_reference = true;
    }
    return ok;
}

void ap_clear_reference(ap_state_t *state)
{
    state->has_reference = false;
    state->reference.u_d = AP_C(0.0);
    state->reference.depth_d = AP_C(0.0);
    state->reference.psi_d = AP_C(0.0);
    state->reference.segment = 0U;
}

void ap_clear_failsafe(ap_state_t *state)
{
    if (state->mode == AP_MODE_FAILSAFE) {
        ap_reset(state);
        state->failsafe_cause = AP_FAILSAFE_NONE;
    }
}

/* Python's max(a, b) and min(a, b) on the integrator format */
static ap_integ_t integ_max(ap_integ_t a, ap_integ_t b)
{
    return ap_integ_lt(a, b) ? b : a;
}

static ap_integ_t integ_min(ap_integ_t a, ap_integ_t b)
{
    return ap_integ_lt(b, a) ? b : a;
}

static void safe_output(ap_output_t *out)
{
    out->x_prop_n = AP_C(0.0);
    out->k_prop_nm = AP_C(0.0);
    out->delta_s = AP_C(0.0);
    out->delta_r = AP_C(0.0);
    ap_mix(AP_C(0.0), AP_C(0.0), &out->fins);
}

static void run_surge(const ap_params_t *params, ap_state_t *state, const ap_surge_input_t *inp,
                      ap_surge_output_t *out)
{
    if (params->surge == AP_SURGE_P) {
        ap_surge_p_step(&params->surge_p, &state->surge_p, inp, out, params->dt);
    } else {
        ap_surge_fl_step(&params->surge_fl, &state->surge_fl, inp, out, params->dt);
    }
}

static void run_depth(const ap_params_t *params, ap_state_t *state, const ap_depth_input_t *inp,
                      ap_depth_output_t *out)
{
    if (params->depth == AP_DEPTH_CASCADED_PID) {
        ap_depth_cascaded_step(&params->depth_cascaded, &state->depth_cascaded, inp, out,
                               params->dt);
    } else {
        ap_depth_switched_step(&params->depth_switched, &state->depth_switched, inp, out,
                               params->dt);
    }
}

static void run_heading(const ap_params_t *params, ap_state_t *state,
                        const ap_heading_input_t *inp, ap_heading_output_t *out)
{
    if (params->heading == AP_HEADING_CASCADED) {
        ap_heading_cascaded_step(&params->heading_cascaded, &state->heading_cascaded, inp, out,
                                 params->dt);
    } else {
        ap_heading_sims_step(&params->heading_sims, &state->heading_sims, inp, out, params->dt);
    }
}

/* Autopilot.measured_limits: what the measured thrust and stern plane cannot do (ap_autopilot.h, 5.) */
static void measured_limits(const ap_params_t *params, const ap_state_t *state,
                            const ap_input_t *in, ap_limited_t *lim_x, ap_limited_t *lim_ds)
{
    const ap_scalar_t x_m = in->measured[0];
    const ap_scalar_t ds_m = in->measured[2];
    const ap_scalar_t x_c = state->has_last_command ? state->last_command[0] : x_m;
    const ap_scalar_t ds_c = state->has_last_command ? state->last_command[2] : ds_m;
    const bool p_unit = params->surge == AP_SURGE_P;
    const ap_scalar_t x_lo = p_unit ? params->surge_p.x_prop_min_n : params->surge_fl.x_prop_min_n;
    const ap_scalar_t x_hi = p_unit ? params->surge_p.x_prop_max_n : params->surge_fl.x_prop_max_n;
    const ap_scalar_t ds_max = (params->depth == AP_DEPTH_CASCADED_PID)
                                   ? params->depth_cascaded.delta_max
                                   : params->depth_switched.delta_max;
    *lim_x = ap_actuator_limited(x_m, x_c, x_lo, x_hi, params->thrust_lag_max_n);
    *lim_ds = ap_actuator_limited(ds_m, ds_c, ap_neg(ds_max), ds_max, params->fin_lag_max_rad);
}

/* Autopilot.envelope_cause: the envelope cause the sensed state trips (ap_autopilot.h, 3.) */
static int32_t envelope_cause(const ap_params_t *params, const ap_state_t *state,
                              ap_scalar_t t_s, const ap_scalar_t *st)
{
    int32_t cause = AP_FAILSAFE_NONE;
    const bool z_ok = ap_is_finite(st[AP_Z]);
    if (z_ok && ap_lt(params->fs_depth_max_m, st[AP_Z])) {
        cause = AP_FAILSAFE_DEPTH_LIMIT;
    } else if (ap_is_finite(st[AP_THETA]) &&
               ap_lt(params->fs_pitch_max_rad, ap_abs(st[AP_THETA]))) {
        cause = AP_FAILSAFE_PITCH_LIMIT;
    } else if (ap_is_finite(st[AP_U]) && ap_lt(st[AP_U], params->fs_speed_min_m_s) && z_ok &&
               ap_lt(AP_SUBMERGED_M, st[AP_Z]) &&
               ap_is_finite(t_s) && ap_is_finite(state->t_start) &&
               ap_is_finite(ap_sub(t_s, state->t_start)) &&
               !ap_lt(ap_sub(t_s, state->t_start), params->fs_grace_s)) {
        cause = AP_FAILSAFE_SPEED_LOW;
    } else {
        /* inside the envelope */
    }
    return cause;
}

/* autopilot.core.PLAUSIBLE_TOL (and PLAUSIBLE_RATE in implausible_state), per state
 * [x y z phi theta psi u v w p q r] */
static const ap_scalar_t plausible_tol[AP_N_STATES] = {
    AP_C(5.0), AP_C(5.0), AP_C(5.0), AP_C(0.5), AP_C(0.5), AP_C(0.5),
    AP_C(2.0), AP_C(2.0), AP_C(2.0), AP_C(2.0), AP_C(2.0), AP_C(2.0)};
#define AP_TWO_PI AP_C(6.283185307179586)

/* autopilot.core.within_tolerance: no state moved further than its plausible_tol (the heading
 * the shorter way round), the limit of a tick 0 s apart and so below the limit of any dt_s >= 0
 * (rate * dt_s >= 0, rounding is monotone): a normal tick passes on one comparison per state
 * (ap_apart: no arithmetic on non-finite values, which the exact check skips anyway) */
static bool within_tolerance(const ap_scalar_t *prev, const ap_scalar_t *st)
{
    /* written out: constant indices make the tolerances immediates, and no loop counter */
    bool apart = ap_apart(st[0], prev[0], plausible_tol[0]) ||
                 ap_apart(st[1], prev[1], plausible_tol[1]) ||
                 ap_apart(st[2], prev[2], plausible_tol[2]) ||
                 ap_apart(st[3], prev[3], plausible_tol[3]) ||
                 ap_apart(st[4], prev[4], plausible_tol[4]) ||
                 ap_apart(st[6], prev[6], plausible_tol[6]) ||
                 ap_apart(st[7], prev[7], plausible_tol[7]) ||
                 ap_apart(st[8], prev[8], plausible_tol[8]) ||
                 ap_apart(st[9], prev[9], plausible_tol[9]) ||
                 ap_apart(st[10], prev[10], plausible_tol[10]) ||
                 ap_apart(st[11], prev[11], plausible_tol[11]);
    if (!apart && ap_apart(st[AP_PSI], prev[AP_PSI], plausible_tol[AP_PSI])) {
        const ap_scalar_t d = ap_abs(ap_sub(st[AP_PSI], prev[AP_PSI]));
        apart = ap_lt(plausible_tol[AP_PSI], ap_sub(AP_TWO_PI, d));
    }
    return !apart;
}

/* autopilot.core.implausible_state: the first state that moved too far from prev (at prev_t)
 * to st (at t_s), or -1; the screen first (a normal tick needs nothing else) */
static int32_t implausible_state(const ap_scalar_t *prev, ap_scalar_t prev_t,
                                 const ap_scalar_t *st, ap_scalar_t t_s)
{
    static const ap_scalar_t plausible_rate[AP_N_STATES] = {
        AP_C(5.0), AP_C(5.0), AP_C(5.0), AP_C(3.0), AP_C(3.0), AP_C(3.0),
        AP_C(5.0), AP_C(5.0), AP_C(5.0), AP_C(20.0), AP_C(20.0), AP_C(20.0)};
    int32_t bad = -1;
    const bool closer = !within_tolerance(prev, st) && ap_is_finite(t_s) && ap_is_finite(prev_t);
    const ap_scalar_t dt_s = closer ? ap_sub(t_s, prev_t) : AP_C(0.0);
    if (closer && ap_is_finite(dt_s) && !ap_lt(dt_s, AP_C(0.0))) {
        for (uint32_t i = 0U; (i < AP_N_STATES) && (bad < 0); ++i) {
            if (ap_is_finite(st[i]) && ap_is_finite(prev[i])) {
                ap_scalar_t d = ap_abs(ap_sub(st[i], prev[i]));
                if (i == AP_PSI) {
                    const ap_scalar_t other = ap_sub(AP_TWO_PI, d);
                    if (ap_lt(other, d)) {
                        d = other;
                    }
                }
                if (ap_is_finite(d) &&
                    ap_lt(ap_add(ap_mul(plausible_rate[i], dt_s), plausible_tol[i]), d)) {
                    bad = (int32_t)i;
                }
            }
        }
    }
    return bad;
}

static void fail_safe_output(ap_state_t *state, ap_output_t *out)
{
    safe_output(out);
    for (uint32_t i = 0U; i < AP_N_GAMMA; ++i) {
        state->telemetry.gamma[i] = AP_C(0.0);
    }
}

void ap_step(const ap_params_t *params, ap_state_t *state, const ap_input_t *in,
             ap_output_t *out)
{
    if (state->mode != AP_MODE_FAILSAFE) {
        const ap_scalar_t t_s = in->t_s;
        if (state->has_t_prev && ap_lt(t_s, state->t_prev)) {
            state->restarts = ap_count_up(state->restarts);
            ap_reset(state);
        }
        state->has_t_prev = true;
        state->t_prev = t_s;
        if (!state->has_t_start) {
            state->has_t_start = true;
            state->t_start = t_s;
        }
        const int32_t envelope = envelope_cause(params, state, t_s, in->state);
        if (envelope != AP_FAILSAFE_NONE) { /* as ap_enter_failsafe */
            state->mode = AP_MODE_FAILSAFE;
            state->failsafe_cause = envelope;
        } else {
            const int32_t bad = state->has_prev ? implausible_state(state->prev, state->prev_t,
                                                                    in->state, t_s)
                                                : -1;
            state->has_prev = true;
            state->prev_t = t_s;
            /* written out: 12 load/store pairs, no copy loop (its counter and branch) */
            const ap_scalar_t *st = in->state;
            state->prev[0] = st[0];
            state->prev[1] = st[1];
            state->prev[2] = st[2];
            state->prev[3] = st[3];
            state->prev[4] = st[4];
            state->prev[5] = st[5];
            state->prev[6] = st[6];
            state->prev[7] = st[7];
            state->prev[8] = st[8];
            state->prev[9] = st[9];
            state->prev[10] = st[10];
            state->prev[11] = st[11];
            if (bad >= 0) {
                state->implausible_count = ap_count_up(state->implausible_count);
                state->implausible_index = bad;
                state->mode = AP_MODE_FAILSAFE;
                state->failsafe_cause = AP_FAILSAFE_SENSOR_IMPLAUSIBLE;
            }
        }
    }
    if (state->mode == AP_MODE_FAILSAFE) {
        fail_safe_output(state, out);
    } else {
        const ap_scalar_t t_s = in->t_s;
        const ap_scalar_t *st = in->state;
        state->mode = AP_MODE_RUNNING;
        state->ticks = ap_count_up(state->ticks);
        const ap_scalar_t dt = params->dt;
        ap_reference_t ref;
        if (state->has_reference) {
            ref = state->reference;
        } else {
            ap_schedule_at(&params->schedule, t_s, &ref);
        }

        /* surge reference ramp: start from the measured speed, slope <= accel max */
        if (!state->has_u_ref) {
            state->u_ref = ap_integ_from(ap_is_finite(st[AP_U]) ? st[AP_U] : AP_C(0.0));
            state->has_u_ref = true;
        }
        const ap_integ_t step_max = params->u_ref_step_max;
        const ap_integ_t du = integ_min(integ_max(ap_integ_sub(ap_integ_from(ref.u_d),
                                                               state->u_ref),
                                                  ap_integ_neg(step_max)),
                                        step_max);
        state->u_ref = ap_integ_sum(state->u_ref, du);
        const ap_scalar_t u_ref = ap_integ_value(state->u_ref);
        const ap_scalar_t u_ref_dot = ap_integ_div(du, dt);

        ap_limited_t lim_x = {false, false};
        ap_limited_t lim_ds = {false, false};
        if (in->has_measured) {
            measured_limits(params, state, in, &lim_x, &lim_ds);
        }

        const ap_surge_input_t si = {u_ref, u_ref_dot, st[AP_U], lim_x.up, lim_x.down};
        const ap_roll_input_t ri = {st[AP_PHI], st[AP_P]};
        const ap_depth_input_t di = {st[AP_Z],     ref.depth_d, st[AP_THETA], st[AP_Q],
                                     st[AP_W],     st[AP_U],    lim_ds.up,    lim_ds.down};
        const ap_heading_input_t hi = {st[AP_PSI], ref.psi_d, AP_C(0.0), st[AP_V], st[AP_R]};
        ap_surge_output_t so;
        ap_roll_output_t ro;
        ap_depth_output_t dout;
        ap_heading_output_t ho;
        run_surge(params, state, &si, &so);
        ap_roll_step(&params->roll, &state->roll, &ri, &ro, dt);
        run_depth(params, state, &di, &dout);
        run_heading(params, state, &hi, &ho);

        if (!(ap_is_finite(so.x_prop_n) && ap_is_finite(ro.k_prop_nm) &&
              ap_is_finite(dout.delta_s) && ap_is_finite(ho.delta_r))) {
            /* absurd finite inputs overflowed inside a controller: no non-finite command */
            state->mode = AP_MODE_FAILSAFE;
            state->failsafe_cause = AP_FAILSAFE_NONFINITE;
            fail_safe_output(state, out);
        } else {
            out->x_prop_n = so.x_prop_n;
            out->k_prop_nm = ro.k_prop_nm;
            out->delta_s = dout.delta_s;
            out->delta_r = ho.delta_r;
            ap_mix(ho.delta_r, dout.delta_s, &out->fins);
            ap_telemetry_t *tm = &state->telemetry;
            tm->t_s = t_s;
            tm->u_ref = u_ref;
            tm->u_ref_dot = u_ref_dot;
            tm->depth_ref = ref.depth_d;
            tm->psi_ref = ref.psi_d;
            tm->segment = ref.segment;
            tm->theta_d = dout.theta_d;
            tm->depth_mode = dout.mode;
            tm->sigma = ho.sigma;
            tm->saturated_surge = so.saturated;
            tm->saturated_roll = ro.saturated;
            tm->saturated_depth = dout.saturated;
            tm->saturated_heading = ho.saturated;
            tm->limited_x_prop_up = lim_x.up;
            tm->limited_x_prop_down = lim_x.down;
            tm->limited_delta_s_up = lim_ds.up;
            tm->limited_delta_s_down = lim_ds.down;
            tm->gamma[0] = out->x_prop_n;
            tm->gamma[1] = out->k_prop_nm;
            tm->gamma[2] = out->delta_s;
            tm->gamma[3] = out->delta_r;
            state->has_last_command = true;
            for (uint32_t i = 0U; i < AP_N_GAMMA; ++i) {
                state->last_command[i] = tm->gamma[i];
            }
        }
    }
}

static uint32_t add_sat(uint32_t a, uint32_t b)
{
    return (a > (UINT32_MAX - b)) ? UINT32_MAX : (a + b);
}

uint32_t ap_nan_count(const ap_params_t *params, const ap_state_t *state)
{
    uint32_t n = (params->surge == AP_SURGE_P) ? state->surge_p.nan_count
                                               : state->surge_fl.nan_count;
    n = add_sat(n, state->roll.nan_count);
    n = add_sat(n, (params->depth == AP_DEPTH_CASCADED_PID) ? state->depth_cascaded.nan_count
                                                            : state->depth_switched.nan_count);
    n = add_sat(n, (params->heading == AP_HEADING_CASCADED) ? state->heading_cascaded.nan_count
                                                            : state->heading_sims.nan_count);
    return n;
}
