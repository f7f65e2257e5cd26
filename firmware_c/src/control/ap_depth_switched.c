/* ap_depth_switched.c - nonlinear switched depth control
 * (autopilot/controllers/depth_switched.py). */
#include "ap_depth_switched.h"

void ap_depth_switched_init(const ap_depth_switched_params_t *params,
                            ap_depth_switched_state_t *state)
{
    (void)params;
    state->switch_count = 0U;
    state->nan_count = 0U;
    ap_depth_switched_reset(state);
}

void ap_depth_switched_reset(ap_depth_switched_state_t *state)
{
    state->mode = AP_DEPTH_MODE_UNSET;
    state->last_delta_s = AP_C(0.0);
    state->last_theta_d = AP_C(0.0);
}

static int32_t next_mode(const ap_depth_switched_params_t *params, int32_t mode, ap_scalar_t dist)
{
    int32_t m = mode;
    if (mode == AP_DEPTH_MODE_UNSET) {
        m = (dist > params->z_s) ? AP_DEPTH_MODE_FAR : AP_DEPTH_MODE_NEAR;
    } else if ((mode == AP_DEPTH_MODE_NEAR) && (dist > ap_add(params->z_s, params->z_hyst))) {
        m = AP_DEPTH_MODE_FAR;
    } else if ((mode == AP_DEPTH_MODE_FAR) && (dist <= params->z_s)) {
        m = AP_DEPTH_MODE_NEAR;
    } else {
        /* no switch */
    }
    return m;
}

void ap_depth_switched_step(const ap_depth_switched_params_t *params,
                            ap_depth_switched_state_t *state, const ap_depth_input_t *inp,
                            ap_depth_output_t *out, ap_scalar_t dt)
{
    if (!(ap_is_finite(inp->z) && ap_is_finite(inp->z_d) && ap_is_finite(inp->theta) &&
          ap_is_finite(inp->q) && ap_is_finite(inp->w) && ap_is_finite(inp->u) &&
          ap_is_finite(dt))) {
        state->nan_count = ap_count_up(state->nan_count);
        out->delta_s = state->last_delta_s;
        out->theta_d = state->last_theta_d;
        out->saturated = false;
        out->mode = (state->mode > 0) ? state->mode : 0;
    } else {
        const ap_scalar_t e = ap_sub(inp->z, inp->z_d); /* x1 */
        const int32_t mode = next_mode(params, state->mode, ap_abs(e));
        if ((mode != state->mode) && (state->mode != AP_DEPTH_MODE_UNSET)) {
            state->switch_count = ap_count_up(state->switch_count);
        }
        state->mode = mode;

        ap_pitch_model_t scheduled;
        const ap_pitch_model_t *m = &params->model;
        if (params->schedule) {
            ap_pitch_model_at(&params->model,
                              ap_div(ap_max(inp->u, params->u_min), params->u0), &scheduled);
            m = &scheduled;
        }
        const ap_scalar_t fq = ap_f_q(m, inp->theta, params->fq_w_terms ? inp->w : AP_C(0.0),
                                      inp->q);
        ap_scalar_t raw;
        ap_scalar_t theta_d;
        if (mode == AP_DEPTH_MODE_NEAR) {
            const ap_scalar_t u = ap_max(inp->u, params->u_min);
            const ap_scalar_t mu1 = params->mu1;
            const ap_scalar_t mu2 = params->mu2;
            const ap_scalar_t mu3 = params->mu3;
            const ap_scalar_t s1 = ap_add(ap_add(mu1, mu2), mu3);
            const ap_scalar_t s2 = ap_add(ap_add(ap_mul(mu1, mu2), ap_mul(mu1, mu3)),
                                          ap_mul(mu2, mu3));
            const ap_scalar_t s3 = ap_mul(ap_mul(mu1, mu2), mu3);
            ap_scalar_t num = ap_div(ap_mul(s3, e), u);
            num = ap_sub(num, ap_mul(s2, inp->theta));
            num = ap_sub(num, ap_mul(s1, inp->q));
            num = ap_sub(num, fq);
            raw = ap_div(num, m->b_q);
            theta_d = ap_div(ap_mul(mu1, e), u); /* the pitch for which x2 = 0 */
        } else {
            theta_d = (e < AP_C(0.0)) ? ap_neg(params->theta_bar) : params->theta_bar;
            const ap_scalar_t x1t = ap_sub(inp->theta, theta_d);
            const ap_scalar_t a = params->mu1_t;
            const ap_scalar_t b = params->mu2_t;
            ap_scalar_t num = ap_sub(ap_mul(ap_mul(ap_neg(a), b), x1t), fq);
            num = ap_sub(num, ap_mul(ap_add(a, b), inp->q));
            raw = ap_div(num, m->b_q);
        }
        const ap_scalar_t o = ap_sat_sym(raw, params->delta_max);
        state->last_delta_s = o;
        state->last_theta_d = theta_d;
        out->delta_s = o;
        out->theta_d = theta_d;
        out->saturated = o != raw;
        out->mode = mode;
    }
}
