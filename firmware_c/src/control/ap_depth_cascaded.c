/* ap_depth_cascaded.c - cascaded depth control (autopilot/controllers/depth_cascaded.py). */
#include "ap_depth_cascaded.h"

void ap_depth_cascaded_init(const ap_depth_cascaded_params_t *params,
                            ap_depth_cascaded_state_t *state)
{
    (void)params;
    state->nan_count = 0U;
    ap_depth_cascaded_reset(state);
}

void ap_depth_cascaded_reset(ap_depth_cascaded_state_t *state)
{
    state->integ_ez = ap_integ_zero();
    state->last_delta_s = AP_C(0.0);
    state->last_theta_d = AP_C(0.0);
}

void ap_depth_cascaded_step(const ap_depth_cascaded_params_t *params,
                            ap_depth_cascaded_state_t *state, const ap_depth_input_t *inp,
                            ap_depth_output_t *out, ap_scalar_t dt)
{
    if (!(ap_is_finite(inp->z) && ap_is_finite(inp->z_d) && ap_is_finite(inp->theta) &&
          ap_is_finite(inp->q) && ap_is_finite(dt))) {
        state->nan_count = ap_count_up(state->nan_count);
        out->delta_s = state->last_delta_s;
        out->theta_d = state->last_theta_d;
        out->saturated = false;
        out->mode = 0;
    } else {
        const ap_scalar_t e_z = ap_sub(inp->z_d, inp->z);
        const ap_scalar_t theta_raw = ap_add(ap_mul(params->K_pz, e_z),
                                             ap_mul(params->K_iz, ap_integ_value(state->integ_ez)));
        const ap_scalar_t theta_d = ap_sat_sym(theta_raw, params->theta_max);
        const ap_scalar_t raw = ap_sub(ap_mul(params->K_theta_p, ap_sub(theta_d, inp->theta)),
                                       ap_mul(params->K_theta_d, inp->q));
        const ap_scalar_t o = ap_sat_sym(raw, params->delta_max);
        const bool saturated = (o != raw) || (theta_d != theta_raw);
        if (!(saturated || inp->limited_up || inp->limited_down)) {
            /* anti-windup: only while both stages are linear and the measured fin follows */
            state->integ_ez = ap_integ_add(state->integ_ez, e_z, dt);
        }
        state->last_delta_s = o;
        state->last_theta_d = theta_d;
        out->delta_s = o;
        out->theta_d = theta_d;
        out->saturated = saturated;
        out->mode = 0;
    }
}
