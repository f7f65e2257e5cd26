/* ap_host.c - host-side conversions and the double-valued tick (see ap_host.h). */
#include "ap_host.h"

#include <math.h>
#include <stddef.h>

ap_scalar_t ap_host_from_double(double x)
{
#if defined(AP_SCALAR_FIXED)
    ap_scalar_t r;
    if (isfinite(x) == 0) {
        r = AP_FIX_NAN;
    } else {
        const double v = x * 65536.0; /* exact: a power of two */
        if (v >= 2147483647.0) {
            r = AP_FIX_MAX;
        } else if (v <= -2147483647.0) {
            r = AP_FIX_MIN;
        } else {
            /* |v| < 2^31: v +- 0.5 is exact, the cast truncates: ties away from zero */
            r = (ap_scalar_t)((v >= 0.0) ? (v + 0.5) : (v - 0.5));
        }
    }
    return r;
#else
    return (ap_scalar_t)x;
#endif
}

double ap_host_to_double(ap_scalar_t x)
{
#if defined(AP_SCALAR_FIXED)
    return (double)x / 65536.0;
#else
    return (double)x;
#endif
}

ap_integ_t ap_host_integ_from_double(double x)
{
#if defined(AP_SCALAR_FIXED)
    ap_integ_t r = 0;
    if (isfinite(x) != 0) {
        const double v = x * 4294967296.0;
        if (v >= 9223372036854774784.0) {
            r = INT64_MAX;
        } else if (v <= -9223372036854774784.0) {
            r = -INT64_MAX;
        } else {
            /* beyond 2^52 the +-0.5 rounds away: v is an integer there anyway */
            r = (ap_integ_t)((v >= 0.0) ? (v + 0.5) : (v - 0.5));
        }
    }
    return r;
#elif defined(AP_SCALAR_FLOAT)
    const float hi = (float)x;
    const ap_integ_t r = {hi, (float)(x - (double)hi)};
    return r;
#else
    return x;
#endif
}

double ap_host_integ_to_double(ap_integ_t x)
{
#if defined(AP_SCALAR_FIXED)
    return (double)x / 4294967296.0;
#elif defined(AP_SCALAR_FLOAT)
    return (double)x.hi + (double)x.lo;
#else
    return x;
#endif
}

const char *ap_host_scalar_name(void)
{
    return AP_SCALAR_NAME;
}

uint32_t ap_host_sizeof_params(void)
{
    return (uint32_t)sizeof(ap_params_t);
}

uint32_t ap_host_sizeof_state(void)
{
    return (uint32_t)sizeof(ap_state_t);
}

void ap_host_step(const ap_params_t *params, ap_state_t *state, double t_s, const double *st,
                  const double *measured, double *out)
{
    ap_input_t in;
    ap_output_t o;
    in.t_s = ap_host_from_double(t_s);
    for (uint32_t i = 0U; i < AP_N_STATES; ++i) {
        in.state[i] = ap_host_from_double(st[i]);
    }
    in.has_measured = measured != NULL;
    for (uint32_t i = 0U; i < AP_N_GAMMA; ++i) {
        in.measured[i] = (measured != NULL) ? ap_host_from_double(measured[i]) : AP_C(0.0);
    }
    ap_step(params, state, &in, &o);
    out[0] = ap_host_to_double(o.x_prop_n);
    out[1] = ap_host_to_double(o.k_prop_nm);
    out[2] = ap_host_to_double(o.delta_s);
    out[3] = ap_host_to_double(o.delta_r);
    out[4] = ap_host_to_double(o.fins.upper_rudder_rad);
    out[5] = ap_host_to_double(o.fins.lower_rudder_rad);
    out[6] = ap_host_to_double(o.fins.port_stern_rad);
    out[7] = ap_host_to_double(o.fins.stbd_stern_rad);
}

void ap_host_telemetry(const ap_state_t *state, double *tm)
{
    const ap_telemetry_t *t = &state->telemetry;
    tm[0] = ap_host_to_double(t->t_s);
    tm[1] = ap_host_to_double(t->u_ref);
    tm[2] = ap_host_to_double(t->u_ref_dot);
    tm[3] = ap_host_to_double(t->depth_ref);
    tm[4] = ap_host_to_double(t->psi_ref);
    tm[5] = (double)t->segment;
    tm[6] = ap_host_to_double(t->theta_d);
    tm[7] = (double)t->depth_mode;
    tm[8] = ap_host_to_double(t->sigma);
    tm[9] = t->saturated_surge ? 1.0 : 0.0;
    tm[10] = t->saturated_roll ? 1.0 : 0.0;
    tm[11] = t->saturated_depth ? 1.0 : 0.0;
    tm[12] = t->saturated_heading ? 1.0 : 0.0;
    for (uint32_t i = 0U; i < AP_N_GAMMA; ++i) {
        tm[13U + i] = ap_host_to_double(t->gamma[i]);
    }
    tm[17] = t->limited_x_prop_up ? 1.0 : 0.0;
    tm[18] = t->limited_x_prop_down ? 1.0 : 0.0;
    tm[19] = t->limited_delta_s_up ? 1.0 : 0.0;
    tm[20] = t->limited_delta_s_down ? 1.0 : 0.0;
}
