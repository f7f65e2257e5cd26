/*
 * ap_heading_cascaded.h - cascaded heading control, Sec. 6.2, eqs. (6.6)-(6.7); the twin of
 * autopilot/controllers/heading_cascaded.py (which also owns HeadingInput/HeadingOutput).
 *
 *   r_d = sat(K_psi wrap(psi_d - psi), +-r_max)
 *   r_d_dot = K_psi (psi_d_dot - r) while r_d is not saturated, else 0
 *   delta_r = (-f_r(v, r) + r_d_dot - K_r (r - r_d)) / b_r             (6.7)
 *
 * Units: psi, psi_d rad; psi_d_dot, r, r_max rad/s; v m/s; delta_r rad; K_psi, K_r 1/s.
 * Saturation: |delta_r| <= delta_max, `saturated` when clamped; sigma = r - r_d (for logs).
 * Non-finite input (psi, psi_d, psi_d_dot, v, r, dt): last delta_r held, sigma 0,
 * nan_count + 1.
 */
#ifndef AP_HEADING_CASCADED_H
#define AP_HEADING_CASCADED_H

#include "ap_common.h"
#include "ap_models.h"

typedef struct {
    ap_scalar_t psi;       /* rad */
    ap_scalar_t psi_d;     /* rad */
    ap_scalar_t psi_d_dot; /* rad/s */
    ap_scalar_t v;         /* m/s */
    ap_scalar_t r;         /* rad/s */
} ap_heading_input_t;

typedef struct {
    ap_scalar_t delta_r; /* rad */
    bool saturated;
    ap_scalar_t sigma; /* sliding variable (SIMS) or yaw-rate error (cascaded), for logs */
} ap_heading_output_t;

/* The non-finite input guard of both heading laws: when psi, psi_d, psi_d_dot, v, r or dt is
 * not finite, out holds last_delta_r (not saturated, sigma 0), *nan_count + 1 and true; else
 * false, out untouched. */
static inline bool ap_heading_hold_on_nan(const ap_heading_input_t *inp, ap_scalar_t dt,
                                          ap_scalar_t last_delta_r, uint32_t *nan_count,
                                          ap_heading_output_t *out)
{
    const bool bad = !(ap_is_finite(inp->psi) && ap_is_finite(inp->psi_d) &&
                       ap_is_finite(inp->psi_d_dot) && ap_is_finite(inp->v) &&
                       ap_is_finite(inp->r) && ap_is_finite(dt));
    if (bad) {
        *nan_count = ap_count_up(*nan_count);
        out->delta_r = last_delta_r;
        out->saturated = false;
        out->sigma = AP_C(0.0);
    }
    return bad;
}

typedef struct {
    ap_scalar_t K_psi; /* 1/s */
    ap_scalar_t r_max; /* rad/s */
    ap_scalar_t K_r;   /* 1/s */
    ap_scalar_t delta_max; /* rad */
    ap_lateral_model_t model;
} ap_heading_cascaded_params_t;

typedef struct {
    ap_scalar_t last_delta_r;
    uint32_t nan_count;
} ap_heading_cascaded_state_t;

void ap_heading_cascaded_init(const ap_heading_cascaded_params_t *params,
                              ap_heading_cascaded_state_t *state);
void ap_heading_cascaded_reset(ap_heading_cascaded_state_t *state);
void ap_heading_cascaded_step(const ap_heading_cascaded_params_t *params,
                              ap_heading_cascaded_state_t *state, const ap_heading_input_t *inp,
                              ap_heading_output_t *out, ap_scalar_t dt);

#endif /* AP_HEADING_CASCADED_H */
