/*
 * ap_depth_switched.h - nonlinear switched depth control, Sec. 5.3, eqs. (5.14)-(5.25); the
 * twin of autopilot/controllers/depth_switched.py (the derivation and errata are there).
 *
 * Near (|z - z_d| <= z_s), three-step backstepping, (5.18) multiplied out:
 *   delta_s = (s3 e / u - s2 theta - s1 q - f_q) / b_q,   e = z - z_d, u = max(u, u_min),
 *   s1 = mu1 + mu2 + mu3, s2 = mu1 mu2 + mu1 mu3 + mu2 mu3, s3 = mu1 mu2 mu3;
 *   theta_d = mu1 e / u.
 * Far (|z - z_d| > z_s + z_hyst after near), the pitch-limited dive (5.24):
 *   theta_d = -sign(z_d - z) theta_bar, x1 = theta - theta_d,
 *   delta_s = (-mu1_t mu2_t x1 - f_q - (mu1_t + mu2_t) q) / b_q.
 * With `schedule` the model is evaluated at max(u, u_min) / u0 (ap_pitch_model_at).
 * Without `fq_w_terms` f_q is evaluated at w = 0: Sec 5.3's f_q, without the pitch model's
 * w, w|w|, w^2 and w q terms (w is still checked finite).
 *
 * Units: z, z_d, z_s, z_hyst m; theta, theta_bar, delta_s rad; q rad/s; w, u, u_min, u0 m/s;
 * mu 1/s. Saturation: |delta_s| <= delta_max, `saturated` when clamped. Non-finite input
 * (z, z_d, theta, q, w, u, dt): last delta_s and theta_d held, nan_count + 1, the last mode
 * (0 before the first step). switch_count counts near <-> far switches.
 * Fixed build: e / u with u >= u_min = 0.3 amplifies by 3.3 at most; s3 e / u stays below
 * 330 for |e| <= 100 m.
 */
#ifndef AP_DEPTH_SWITCHED_H
#define AP_DEPTH_SWITCHED_H

#include "ap_depth_cascaded.h"
#include "ap_models.h"

#define AP_DEPTH_MODE_NEAR ((int32_t)0)
#define AP_DEPTH_MODE_FAR ((int32_t)1)
#define AP_DEPTH_MODE_UNSET ((int32_t)-1)

typedef struct {
    ap_scalar_t mu1;       /* 1/s */
    ap_scalar_t mu2;       /* 1/s */
    ap_scalar_t mu3;       /* 1/s */
    ap_scalar_t mu1_t;     /* 1/s, far-mode pitch backstepping (5.24) */
    ap_scalar_t mu2_t;     /* 1/s */
    ap_scalar_t theta_bar; /* rad, pitch limit against stall */
    ap_scalar_t z_s;       /* m, switch distance */
    ap_scalar_t z_hyst;    /* m, switching hysteresis */
    ap_scalar_t u_min;     /* m/s, floor for the divisions by u */
    ap_scalar_t delta_max; /* rad */
    ap_pitch_model_t model; /* at the design speed u0 */
    ap_scalar_t u0;        /* m/s, design speed of model */
    bool schedule;         /* evaluate the model at the measured speed */
    bool fq_w_terms;       /* f_q with the model's w terms (else Sec 5.3's f_q: w = 0) */
} ap_depth_switched_params_t;

typedef struct {
    int32_t mode; /* AP_DEPTH_MODE_* */
    ap_scalar_t last_delta_s;
    ap_scalar_t last_theta_d;
    uint32_t switch_count;
    uint32_t nan_count;
} ap_depth_switched_state_t;

void ap_depth_switched_init(const ap_depth_switched_params_t *params,
                            ap_depth_switched_state_t *state);
void ap_depth_switched_reset(ap_depth_switched_state_t *state);
void ap_depth_switched_step(const ap_depth_switched_params_t *params,
                            ap_depth_switched_state_t *state, const ap_depth_input_t *inp,
                            ap_depth_output_t *out, ap_scalar_t dt);

#endif /* AP_DEPTH_SWITCHED_H */
