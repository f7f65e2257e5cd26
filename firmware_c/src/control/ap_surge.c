/* ap_surge.c - surge P and feedback linearization (autopilot/controllers/surge.py). */
#include "ap_surge.h"

void ap_surge_p_init(const ap_surge_p_params_t *params, ap_surge_p_state_t *state)
{
    (void)params;
    state->nan_count = 0U;
    ap_surge_p_reset(state);
}

void ap_surge_p_reset(ap_surge_p_state_t *state)
{
    state->last_x_prop_n = AP_C(0.0);
}

void ap_surge_p_step(const ap_surge_p_params_t *params, ap_surge_p_state_t *state,
                     const ap_surge_input_t *inp, ap_surge_output_t *out, ap_scalar_t dt)
{
    if (!(ap_is_finite(inp->u_d) && ap_is_finite(inp->u) && ap_is_finite(dt))) {
        state->nan_count = ap_count_up(state->nan_count);
        out->x_prop_n = state->last_x_prop_n;
        out->saturated = false;
    } else {
        const ap_scalar_t raw = ap_mul(params->K_P_u, ap_sub(inp->u_d, inp->u));
        const ap_scalar_t o = ap_sat(raw, params->x_prop_min_n, params->x_prop_max_n);
        state->last_x_prop_n = o;
        out->x_prop_n = o;
        out->saturated = o != raw;
    }
}

void ap_surge_fl_init(const ap_surge_fl_params_t *params, ap_surge_fl_state_t *state)
{
    (void)params;
    state->nan_count = 0U;
    ap_surge_fl_reset(state);
}

void ap_surge_fl_reset(ap_surge_fl_state_t *state)
{
    state->integ_e_u = ap_integ_zero();
    state->last_x_prop_n = AP_C(0.0);
}

void ap_surge_fl_step(const ap_surge_fl_params_t *params, ap_surge_fl_state_t *state,
                      const ap_surge_input_t *inp, ap_surge_output_t *out, ap_scalar_t dt)
{
    if (!(ap_is_finite(inp->u_d) && ap_is_finite(inp->u_d_dot) && ap_is_finite(inp->u) &&
          ap_is_finite(dt))) {
        state->nan_count = ap_count_up(state->nan_count);
        out->x_prop_n = state->last_x_prop_n;
        out->saturated = false;
    } else {
        const ap_scalar_t u = inp->u;
        const ap_scalar_t e_u = ap_sub(u, inp->u_d);
        const ap_scalar_t f_u = ap_add(ap_mul(ap_mul(params->f_uu, u), ap_abs(u)), params->f_u0);
        ap_scalar_t num = ap_add(ap_neg(f_u), inp->u_d_dot);
        num = ap_sub(num, ap_mul(params->K_p_u, e_u));
        num = ap_sub(num, ap_mul(params->K_i_u, ap_integ_value(state->integ_e_u)));
        const ap_scalar_t raw = ap_div(num, params->b_u);
        const ap_scalar_t o = ap_sat(raw, params->x_prop_min_n, params->x_prop_max_n);
        /* d(out)/d(integ) = -K_i_u / b_u < 0 */
        state->integ_e_u = ap_integrate_clamped(state->integ_e_u, e_u, dt,
                                                (o < raw) || inp->limited_up,
                                                (o > raw) || inp->limited_down, AP_C(-1.0));
        state->last_x_prop_n = o;
        out->x_prop_n = o;
        out->saturated = o != raw;
    }
}
