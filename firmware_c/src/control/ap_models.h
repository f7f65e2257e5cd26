/*
 * ap_models.h - model terms the controllers evaluate: f_q of (5.4) and f_r of (6.5);
 * the twin of autopilot/controllers/models.py. Coefficient records only: the numbers come
 * from the Python design model (autopilot/vehicle_model.py) through the params.
 *
 * Scaling: SI per term (1/s^2 for f_q and f_r). Fixed build: every
 * product and sum saturates at +-32768 (reached only for rates far outside the vehicle's
 * envelope, e.g. |q| > 38 rad/s in q_abs_q q|q|). Inputs must be finite (callers check).
 */
#ifndef AP_MODELS_H
#define AP_MODELS_H

#include "ap_scalar.h"

/* q_dot = f_q(theta, w, q) + b_q delta_s at the design speed (PitchModel). */
typedef struct {
    ap_scalar_t sin_theta;
    ap_scalar_t cos_theta;
    ap_scalar_t w;
    ap_scalar_t q;
    ap_scalar_t w_abs_w;
    ap_scalar_t q_abs_q;
    ap_scalar_t w2;
    ap_scalar_t q2;
    ap_scalar_t wq;
    ap_scalar_t const_;  /* Python's `const` (a C keyword) */
    ap_scalar_t b_q;
} ap_pitch_model_t;

/* v_dot = f_v + b_v delta_r, r_dot = f_r + b_r delta_r at the design speed (LateralModel). */
typedef struct {
    ap_scalar_t fv_v;
    ap_scalar_t fv_r;
    ap_scalar_t fv_vv; /* coefficient of v|v| */
    ap_scalar_t fv_rr; /* coefficient of r|r| */
    ap_scalar_t fr_v;
    ap_scalar_t fr_r;
    ap_scalar_t fr_vv;
    ap_scalar_t fr_rr;
    ap_scalar_t b_v;
    ap_scalar_t b_r;
} ap_lateral_model_t;

/* The model at speed ratio * u0 (pitch_model_at): w, q terms times ratio, const and b_q
 * times ratio^2 (models.PITCH_SPEED_POWERS). */
void ap_pitch_model_at(const ap_pitch_model_t *m, ap_scalar_t ratio, ap_pitch_model_t *out);

/* f_q(theta, w, q), in Python's term order. */
ap_scalar_t ap_f_q(const ap_pitch_model_t *m, ap_scalar_t theta, ap_scalar_t w, ap_scalar_t q);

/* f_r(v, r) of (6.5) (the cascaded heading law's; f_v is not needed at run time). */
ap_scalar_t ap_f_r(const ap_lateral_model_t *m, ap_scalar_t v, ap_scalar_t r);

#endif /* AP_MODELS_H */
