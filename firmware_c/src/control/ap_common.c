/* ap_common.c - shared controller helpers (autopilot/controllers/common.py). */
#include "ap_common.h"

#define AP_PI AP_C(3.141592653589793)
#if defined(AP_SCALAR_FIXED)
/* the period 2 pi_Q (411774, not round(2 pi 2^16) = 411775): the result then lies in
 * [-pi_Q, pi_Q) as Python's in [-pi, pi); the period is 0.83 LSB short of 2 pi, an error that
 * needs more than one turn of input to show (the controllers wrap differences of angles
 * within +-2 pi) */
#define AP_TWO_PI ((ap_scalar_t)(2 * AP_FIX_PI))
#else
#define AP_TWO_PI AP_C(6.283185307179586) /* 2.0 * math.pi, exactly as Python forms it */
#endif

/* Python's float a % m for m > 0: fmod (exact), moved into [0, m) when negative. */
static ap_scalar_t ap_mod_floor(ap_scalar_t a, ap_scalar_t m)
{
    ap_scalar_t r = ap_fmod(a, m);
    if (r < AP_C(0.0)) {
        r = ap_add(r, m);
    } else if (r > AP_C(0.0)) {
        /* already in (0, m) */
    } else {
        r = AP_C(0.0); /* Python gives +0.0 (copysign(0, m)) */
    }
    return r;
}

ap_scalar_t ap_wrap_pi(ap_scalar_t angle)
{
    return ap_sub(ap_mod_floor(ap_add(angle, AP_PI), AP_TWO_PI), AP_PI);
}

ap_limited_t ap_actuator_limited(ap_scalar_t measured, ap_scalar_t commanded, ap_scalar_t lo,
                                 ap_scalar_t hi, ap_scalar_t lag_max)
{
    ap_limited_t r = {false, false};
    if (ap_is_finite(measured)) {
        const ap_scalar_t lag = ap_sub(commanded, measured);
        r.up = (measured >= ap_sub(hi, lag_max)) || (lag > lag_max);
        r.down = (measured <= ap_add(lo, lag_max)) || (lag < ap_neg(lag_max));
    }
    return r;
}

ap_integ_t ap_integrate_clamped(ap_integ_t integ, ap_scalar_t err, ap_scalar_t dt,
                                bool saturated_high, bool saturated_low, ap_scalar_t gain_sign)
{
    const ap_scalar_t push = ap_mul(gain_sign, err);
    ap_integ_t r = integ;
    if (!((saturated_high && (push > AP_C(0.0))) || (saturated_low && (push < AP_C(0.0))))) {
        r = ap_integ_add(integ, err, dt);
    }
    return r;
}
