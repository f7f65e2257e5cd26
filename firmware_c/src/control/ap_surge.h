/*
 * ap_surge.h - surge speed controllers, Sec. 4.1; the twin of autopilot/controllers/surge.py.
 *
 *   ap_surge_p_*   X_prop = K_P_u (u_d - u)                                       (4.4)-(4.6)
 *   ap_surge_fl_*  X_prop = (1/b_u)(-f_u(u) + u_d_dot - K_p_u e_u - K_i_u int e_u),
 *                  e_u = u - u_d, f_u = f_uu u|u| + f_u0                          (4.7)-(4.8)
 *
 * Units: u, u_d m/s; u_d_dot m/s^2; X_prop N; K_P_u N/(m/s); K_p_u 1/s; K_i_u 1/s^2; b_u 1/kg.
 * Saturation: X_prop in [x_prop_min_n, x_prop_max_n], `saturated` when clamped; the FL
 * integrator is held while the output is saturated in the direction its error pushes, or
 * while the measured thrust cannot follow in that direction (limited_up / limited_down, from
 * the actuator feedback; both false without it).
 * Non-finite input (u_d, u, dt; and u_d_dot for FL): last output held, nan_count + 1.
 * Fixed build: the integrator is Q32.32 (exact accumulation); 1/b_u = 31.4 scales one LSB of
 * the numerator to 4.8e-4 N.
 */
#ifndef AP_SURGE_H
#define AP_SURGE_H

#include "ap_common.h"

typedef struct {
    ap_scalar_t u_d;     /* m/s, desired surge speed */
    ap_scalar_t u_d_dot; /* m/s^2, its derivative (feedforward) */
    ap_scalar_t u;       /* m/s, measured surge speed */
    bool limited_up;     /* the measured thrust cannot rise further (ap_actuator_limited) */
    bool limited_down;   /* ... cannot fall further */
} ap_surge_input_t;

typedef struct {
    ap_scalar_t x_prop_n;
    bool saturated;
} ap_surge_output_t;

/* --- proportional --- */

typedef struct {
    ap_scalar_t K_P_u; /* N/(m/s) */
    ap_scalar_t x_prop_min_n;
    ap_scalar_t x_prop_max_n;
} ap_surge_p_params_t;

typedef struct {
    ap_scalar_t last_x_prop_n;
    uint32_t nan_count;
} ap_surge_p_state_t;

void ap_surge_p_init(const ap_surge_p_params_t *params, ap_surge_p_state_t *state);
void ap_surge_p_reset(ap_surge_p_state_t *state);
void ap_surge_p_step(const ap_surge_p_params_t *params, ap_surge_p_state_t *state,
                     const ap_surge_input_t *inp, ap_surge_output_t *out, ap_scalar_t dt);

/* --- feedback linearization with PI error dynamics --- */

typedef struct {
    ap_scalar_t f_uu;  /* 1/m, coefficient of u|u| in f_u (4.3) */
    ap_scalar_t f_u0;  /* m/s^2, constant part of f_u */
    ap_scalar_t b_u;   /* 1/kg, input gain of (4.3) */
    ap_scalar_t K_p_u; /* 1/s, = 2 zeta omega_n */
    ap_scalar_t K_i_u; /* 1/s^2, = omega_n^2 */
    ap_scalar_t x_prop_min_n;
    ap_scalar_t x_prop_max_n;
} ap_surge_fl_params_t;

typedef struct {
    ap_integ_t integ_e_u; /* m, integral of e_u = u - u_d */
    ap_scalar_t last_x_prop_n;
    uint32_t nan_count;
} ap_surge_fl_state_t;

void ap_surge_fl_init(const ap_surge_fl_params_t *params, ap_surge_fl_state_t *state);
void ap_surge_fl_reset(ap_surge_fl_state_t *state);
void ap_surge_fl_step(const ap_surge_fl_params_t *params, ap_surge_fl_state_t *state,
                      const ap_surge_input_t *inp, ap_surge_output_t *out, ap_scalar_t dt);

#endif /* AP_SURGE_H */
