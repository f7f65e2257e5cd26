/*
 * ap_common.h - helpers every controller shares; the twin of autopilot/controllers/common.py.
 *
 * Conventions of every controller unit (STYLE.md habit 2), as in the Python package:
 *   ap_<unit>_params_t (const), ap_<unit>_state_t (integrators, last output, counters),
 *   ap_<unit>_input_t / ap_<unit>_output_t;
 *   ap_<unit>_init(params, state), ap_<unit>_reset(state),
 *   ap_<unit>_step(params, state, inp, out, dt);
 *   dt is an argument, never stored; nothing reads a clock; no heap, no globals.
 *   Every output is saturated at the actuator limit in the params and says so (saturated);
 *   integrators do not wind up while the output is saturated in the direction of the error,
 *   nor while the measured actuator cannot follow in that direction (limited_up /
 *   limited_down of the input, from ap_actuator_limited and the actuator feedback).
 *   A non-finite input (or dt) changes no state but nan_count (saturating at UINT32_MAX) and
 *   returns the last good output (zero before the first good step). In the fixed build
 *   "non-finite" is AP_FIX_NAN, the conversion of a non-finite value (ap_fix.h).
 *   Pointers are not checked: every pointer argument must point to a valid object.
 */
#ifndef AP_COMMON_H
#define AP_COMMON_H

#include "ap_scalar.h"

/* Clamp x to [lo, hi]: Python's `lo if x < lo else hi if x > hi else x`. Exact. */
static inline ap_scalar_t ap_sat(ap_scalar_t x, ap_scalar_t lo, ap_scalar_t hi)
{
    ap_scalar_t r = x;
    if (x < lo) {
        r = lo;
    } else if (x > hi) {
        r = hi;
    } else {
        /* inside: x */
    }
    return r;
}

/* ap_sat(x, -limit, limit). */
static inline ap_scalar_t ap_sat_sym(ap_scalar_t x, ap_scalar_t limit)
{
    return ap_sat(x, ap_neg(limit), limit);
}

/* Python's max(a, b): a unless b > a. */
static inline ap_scalar_t ap_max(ap_scalar_t a, ap_scalar_t b)
{
    return (b > a) ? b : a;
}

/* nan_count + 1, saturating at UINT32_MAX. */
static inline uint32_t ap_count_up(uint32_t n)
{
    uint32_t r = n;
    if (n < UINT32_MAX) {
        r = n + 1U;
    }
    return r;
}

/* Wrap an angle to [-pi, pi): Python's (angle + pi) % (2 pi) - pi, the same floored modulo
 * (fmod, then + 2 pi when negative). Finite input; double: bit-identical to CPython. Fixed:
 * exact integer arithmetic with pi_Q = 205887/65536 and the period 2 pi_Q: the identity on
 * [-pi_Q, pi_Q), off by 0.83 LSB per turn of input beyond. */
ap_scalar_t ap_wrap_pi(ap_scalar_t angle);

/* What a measured actuator cannot do (autopilot/controllers/common.py actuator_limited). */
typedef struct {
    bool up;   /* it cannot move its output further up */
    bool down; /* ... further down */
} ap_limited_t;

/* up: measured >= hi - lag_max (near its upper limit) or commanded - measured > lag_max (it
 * trails a command above it); down: the mirror images. Non-finite measured (no feedback): both
 * false. commanded, lo, hi, lag_max finite. Fixed: exact (sums and comparisons only). */
ap_limited_t ap_actuator_limited(ap_scalar_t measured, ap_scalar_t commanded, ap_scalar_t lo,
                                 ap_scalar_t hi, ap_scalar_t lag_max);

/* Conditional integration (anti-windup): integ + err * dt unless the output is saturated and
 * the integrator would push it further (gain_sign = sign of d(output)/d(integrator)).
 * Fixed: exact in Q32.32 (ap_fix_acc_mac), saturating at +-2^63. */
ap_integ_t ap_integrate_clamped(ap_integ_t integ, ap_scalar_t err, ap_scalar_t dt,
                                bool saturated_high, bool saturated_low, ap_scalar_t gain_sign);

#endif /* AP_COMMON_H */
