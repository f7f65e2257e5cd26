/* ap_heading_cascaded.c - cascaded heading control
 * (autopilot/controllers/heading_cascaded.py). */
#include "ap_heading_cascaded.h"

void ap_heading_cascaded_init(const ap_heading_cascaded_params_t *params,
                              ap_heading_cascaded_state_t *state)
{
    (void)params;
    state->nan_count = 0U;
    ap_heading_cascaded_reset(state);
}

void ap_heading_cascaded_reset(ap_heading_cascaded_state_t *state)
{
    state->last_delta_r = AP_C(0.0);
}

void ap_heading_cascaded_step(const ap_heading_cascaded_params_t *params,
                              ap_heading_cascaded_state_t *state, const ap_heading_input_t *inp,
                              ap_heading_output_t *out, ap_scalar_t dt)
{
    if (!ap_heading_hold_on_nan(inp, dt, state->last_delta_r, &state->nan_count, out)) {
        const ap_scalar_t r_cmd = ap_mul(params->K_psi, ap_wrap_pi(ap_sub(inp->psi_d, inp->psi)));
        const ap_scalar_t r_d = ap_sat_sym(r_cmd, params->r_max);
        const ap_scalar_t r_d_dot = (r_d == r_cmd)
            ? ap_mul(params->K_psi, ap_sub(inp->psi_d_dot, inp->r)) : AP_C(0.0);
        const ap_scalar_t e_r = ap_sub(inp->r, r_d);
        ap_scalar_t num = ap_add(ap_neg(ap_f_r(&params->model, inp->v, inp->r)), r_d_dot);
        num = ap_sub(num, ap_mul(params->K_r, e_r));
        const ap_scalar_t raw = ap_div(num, params->model.b_r);
        const ap_scalar_t o = ap_sat_sym(raw, params->delta_max);
        state->last_delta_r = o;
        out->delta_r = o;
        out->saturated = o != raw;
        out->sigma = e_r;
    }
}
