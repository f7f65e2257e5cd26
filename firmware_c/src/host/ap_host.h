/*
 * ap_host.h - host-side glue (never built for the target): conversions between double and
 * ap_scalar_t, and a double-in/double-out tick for the cffi binding, the C tests and the bench.
 *
 * ap_host_from_double: double build: identity; float: round to nearest float (C conversion);
 * fixed: non-finite -> AP_FIX_NAN, otherwise round(x 2^16) to nearest with ties away from zero,
 * saturated to +-(2^31 - 1) (|x| >= 32768 saturates). ap_host_to_double is exact.
 * autopilot/c_binding.py documents the same rule and tests/test_firmware_fixmath.py checks it.
 */
#ifndef AP_HOST_H
#define AP_HOST_H

#include "ap_autopilot.h"

#define AP_HOST_N_OUT 8U
#define AP_HOST_N_TELEMETRY 21U

ap_scalar_t ap_host_from_double(double x);
double ap_host_to_double(ap_scalar_t x);

/* The same for the integrator format: double; float: hi = (float)x, lo = (float)(x - hi);
 * fixed: round(x 2^32), ties away from zero, saturated to +-(2^63 - 1), non-finite -> 0. */
ap_integ_t ap_host_integ_from_double(double x);
double ap_host_integ_to_double(ap_integ_t x);

/* The name of this build's scalar: "double", "float" or "fixed". */
const char *ap_host_scalar_name(void);

/* sizeof(ap_params_t), sizeof(ap_state_t): the binding checks its layout against them. */
uint32_t ap_host_sizeof_params(void);
uint32_t ap_host_sizeof_state(void);

/* ap_step on doubles: st[AP_N_STATES] and measured[AP_N_GAMMA] (the actuator feedback,
 * X_prop K_prop delta_s delta_r; NULL: none, has_measured false) converted with
 * ap_host_from_double; out[8] = X_prop K_prop delta_s delta_r, then the four fins (upper lower
 * port stbd), back to double. */
void ap_host_step(const ap_params_t *params, ap_state_t *state, double t_s, const double *st,
                  const double *measured, double *out);

/* The telemetry as doubles, in this order: t_s u_ref u_ref_dot depth_ref psi_ref segment
 * theta_d depth_mode sigma sat_surge sat_roll sat_depth sat_heading gamma[4]
 * lim_x_prop_up lim_x_prop_down lim_delta_s_up lim_delta_s_down. */
void ap_host_telemetry(const ap_state_t *state, double *tm);

#endif /* AP_HOST_H */
