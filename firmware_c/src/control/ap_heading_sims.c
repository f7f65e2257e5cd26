/* ap_heading_sims.c - SIMS sliding-mode heading control
 * (autopilot/controllers/heading_sims.py). */
#include "ap_heading_sims.h"

void ap_heading_sims_init(const ap_heading_sims_params_t *params, ap_heading_sims_state_t *state)
{
    (void)params;
    state->nan_count = 0U;
    ap_heading_sims_reset(state);
}

void ap_heading_sims_reset(ap_heading_sims_state_t *state)
{
    state->last_delta_r = AP_C(0.0);
}

void ap_heading_sims_step(const ap_heading_sims_params_t *params, ap_heading_sims_state_t *state,
                          const ap_heading_input_t *inp, ap_heading_output_t *out,
                          ap_scalar_t dt)
{
    if (!ap_heading_hold_on_nan(inp, dt, state->last_delta_r, &state->nan_count, out)) {
        const ap_scalar_t v = inp->v;
        const ap_scalar_t r = inp->r;
        const ap_scalar_t e_psi = ap_wrap_pi(ap_sub(inp->psi, inp->psi_d));
        const ap_scalar_t sigma = ap_add(ap_add(ap_mul(params->h_v, v), ap_mul(params->h_r, r)),
                                         ap_mul(params->h_psi, e_psi));
        const ap_lateral_model_t *m = &params->model;
        const ap_scalar_t abs_v = ap_abs(v);
        const ap_scalar_t abs_r = ap_abs(r);
        const ap_scalar_t fv_hat = ap_add(ap_mul(ap_mul(m->fv_vv, v), abs_v),
                                          ap_mul(ap_mul(m->fv_rr, r), abs_r));
        const ap_scalar_t fr_hat = ap_add(ap_mul(ap_mul(m->fr_vv, v), abs_v),
                                          ap_mul(ap_mul(m->fr_rr, r), abs_r));
        const ap_scalar_t h_f = ap_add(ap_mul(params->h_v, fv_hat), ap_mul(params->h_r, fr_hat));
        const ap_scalar_t h_xd_dot = ap_mul(params->h_psi, inp->psi_d_dot);
        const ap_scalar_t u_hat = ap_neg(ap_add(ap_add(ap_mul(params->k_v, v),
                                                       ap_mul(params->k_r, r)),
                                                ap_mul(params->k_psi, e_psi)));
        ap_scalar_t num = ap_sub(h_xd_dot, h_f);
        num = ap_sub(num, ap_mul(params->eta, ap_tanh(ap_div(sigma, params->phi))));
        const ap_scalar_t u_bar = ap_div(num, params->h_B);
        const ap_scalar_t raw = ap_add(u_hat, u_bar);
        const ap_scalar_t o = ap_sat_sym(raw, params->delta_max);
        state->last_delta_r = o;
        out->delta_r = o;
        out->saturated = o != raw;
        out->sigma = sigma;
    }
}
