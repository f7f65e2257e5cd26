/*
 * ap_depth_cascaded.h - cascaded depth control, Sec. 5.2.2; the twin of
 * autopilot/controllers/depth_cascaded.py (which also owns DepthInput/DepthOutput).
 *
 *   theta_d = sat(K_pz (z_d - z) + K_iz int(z_d - z), +-theta_max)        (5.13), Fig 5.4
 *   delta_s = sat(K_theta_p (theta_d - theta) - K_theta_d q, +-delta_max)  (5.12)
 *
 * Units: z, z_d m (down positive); theta rad; q rad/s; delta_s rad; K_pz rad/m; K_iz
 * rad/(m s). Saturation: both stages; `saturated` if either clamps; the depth integrator
 * moves only while both are linear and the measured stern plane follows (neither limited_up
 * nor limited_down, from the actuator feedback; both false without it; the switched law has
 * no integrator and ignores them). Non-finite input (z, z_d, theta, q, dt; w and u are not
 * used): last delta_s and theta_d held, nan_count + 1, mode 0.
 */
#ifndef AP_DEPTH_CASCADED_H
#define AP_DEPTH_CASCADED_H

#include "ap_common.h"

typedef struct {
    ap_scalar_t z;     /* m, depth (down positive) */
    ap_scalar_t z_d;   /* m */
    ap_scalar_t theta; /* rad */
    ap_scalar_t q;     /* rad/s */
    ap_scalar_t w;     /* m/s */
    ap_scalar_t u;     /* m/s */
    bool limited_up;   /* the measured delta_s cannot rise further (ap_actuator_limited) */
    bool limited_down; /* ... cannot fall further */
} ap_depth_input_t;

typedef struct {
    ap_scalar_t delta_s; /* rad */
    ap_scalar_t theta_d; /* rad, the pitch the controller asks for (for logs) */
    bool saturated;
    int32_t mode; /* 0 near/linear, 1 far (switched only) */
} ap_depth_output_t;

typedef struct {
    ap_scalar_t K_pz;      /* rad/m (negative: deeper target -> nose down) */
    ap_scalar_t K_iz;      /* rad/(m s) */
    ap_scalar_t theta_max; /* rad */
    ap_scalar_t K_theta_p; /* rad/rad */
    ap_scalar_t K_theta_d; /* rad/(rad/s) */
    ap_scalar_t delta_max; /* rad */
} ap_depth_cascaded_params_t;

typedef struct {
    ap_integ_t integ_ez; /* m s, integral of z_d - z */
    ap_scalar_t last_delta_s;
    ap_scalar_t last_theta_d;
    uint32_t nan_count;
} ap_depth_cascaded_state_t;

void ap_depth_cascaded_init(const ap_depth_cascaded_params_t *params,
                            ap_depth_cascaded_state_t *state);
void ap_depth_cascaded_reset(ap_depth_cascaded_state_t *state);
void ap_depth_cascaded_step(const ap_depth_cascaded_params_t *params,
                            ap_depth_cascaded_state_t *state, const ap_depth_input_t *inp,
                            ap_depth_output_t *out, ap_scalar_t dt);

#endif /* AP_DEPTH_CASCADED_H */
