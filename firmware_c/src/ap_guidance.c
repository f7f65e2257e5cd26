/* ap_guidance.c - line-of-sight waypoint guidance (autopilot/guidance.py). */
#include "ap_guidance.h"

#if defined(AP_SCALAR_DOUBLE) || defined(AP_SCALAR_FLOAT)

#define AP_R(x) ((ap_real_t)(x))
#define GUIDANCE_PI AP_R(3.14159265358979311600e+00)
#define GUIDANCE_HALF_PI AP_R(1.57079632679489655800e+00)
#define GUIDANCE_TWO_PI AP_R(6.28318530717958623200e+00)
#define SQRT_ITERATIONS 200

static bool finite_r(ap_real_t x)
{
    return (x - x) == AP_R(0.0); /* NaN for an infinity or a NaN */
}

static ap_real_t abs_r(ap_real_t x)
{
    return (x < AP_R(0.0)) ? -x : x;
}

ap_real_t ap_guidance_atan(ap_real_t x)
{
    static const ap_real_t atanhi[4] = {
        AP_R(4.63647609000806093515e-01), AP_R(7.85398163397448278999e-01),
        AP_R(9.82793723247329054082e-01), AP_R(1.57079632679489655800e+00)};
    static const ap_real_t atanlo[4] = {
        AP_R(2.26987774529616870924e-17), AP_R(3.06161699786838301793e-17),
        AP_R(1.39033110312309984516e-17), AP_R(6.12323399573676603587e-17)};
    static const ap_real_t at[11] = {
        AP_R(3.33333333333329318027e-01), AP_R(-1.99999999998764832476e-01),
        AP_R(1.42857142725034663711e-01), AP_R(-1.11111104054623557880e-01),
        AP_R(9.09088713343650656196e-02), AP_R(-7.69187620504482999495e-02),
        AP_R(6.66107313738753120669e-02), AP_R(-5.83357013379057348645e-02),
        AP_R(4.97687799461593236017e-02), AP_R(-3.65315727442169155270e-02),
        AP_R(1.62858201153657823623e-02)};
    const bool neg = x < AP_R(0.0);
    ap_real_t ax = neg ? -x : x;
    ap_real_t z;
    int k = -1;
    bool tiny = false;
    if (ax >= AP_R(7.378697629483821e19)) { /* 2^66 */
        k = 4;
    } else if (ax < AP_R(0.4375)) {
        tiny = ax < AP_R(1.862645149230957e-09); /* 2^-29 */
    } else if (ax < AP_R(1.1875)) {
        if (ax < AP_R(0.6875)) {
            k = 0;
            ax = ((AP_R(2.0) * ax) - AP_R(1.0)) / (AP_R(2.0) + ax);
        } else {
            k = 1;
            ax = (ax - AP_R(1.0)) / (ax + AP_R(1.0));
        }
    } else if (ax < AP_R(2.4375)) {
        k = 2;
        ax = (ax - AP_R(1.5)) / (AP_R(1.0) + (AP_R(1.5) * ax));
    } else {
        k = 3;
        ax = AP_R(-1.0) / ax;
    }
    if (tiny) {
        z = ax;
    } else if (k == 4) {
        z = atanhi[3] + atanlo[3];
    } else {
        z = ax * ax;
        const ap_real_t w = z * z;
        const ap_real_t s1 =
            z * (at[0] + (w * (at[2] + (w * (at[4] + (w * (at[6] + (w * (at[8] +
                                                                          (w * at[10]))))))))));
        const ap_real_t s2 =
            w * (at[1] + (w * (at[3] + (w * (at[5] + (w * (at[7] + (w * at[9]))))))));
        if (k < 0) {
            z = ax - (ax * (s1 + s2));
        } else {
            z = atanhi[k] - (((ax * (s1 + s2)) - atanlo[k]) - ax);
        }
    }
    return neg ? -z : z;
}

ap_real_t ap_guidance_atan2(ap_real_t y, ap_real_t x)
{
    ap_real_t a;
    if ((x == AP_R(0.0)) && (y == AP_R(0.0))) {
        a = AP_R(0.0);
    } else if (abs_r(y) <= abs_r(x)) {
        a = ap_guidance_atan(y / x);
        if (x < AP_R(0.0)) {
            a = (y >= AP_R(0.0)) ? (a + GUIDANCE_PI) : (a - GUIDANCE_PI);
        }
    } else {
        a = GUIDANCE_HALF_PI - ap_guidance_atan(x / y);
        if (y < AP_R(0.0)) {
            a = a - GUIDANCE_PI;
        }
    }
    return a;
}

ap_real_t ap_guidance_sqrt(ap_real_t v)
{
    ap_real_t y = AP_R(0.0);
    if (v > AP_R(0.0)) {
        y = (v > AP_R(1.0)) ? v : AP_R(1.0);
        bool more = true;
        for (int i = 0; more && (i < SQRT_ITERATIONS); ++i) {
            const ap_real_t n = AP_R(0.5) * (y + (v / y));
            more = n < y;
            if (more) {
                y = n;
            }
        }
    }
    return y;
}

bool ap_guidance_params_valid(const ap_guidance_params_t *params)
{
    bool ok = (params->n_wp >= 1U) && (params->n_wp <= AP_GUIDANCE_WP_MAX) &&
              finite_r(params->lookahead_m) && finite_r(params->radius_m) &&
              (params->lookahead_m > AP_R(0.0)) && (params->radius_m > AP_R(0.0));
    for (uint32_t i = 0U; ok && (i < params->n_wp); ++i) {
        ok = finite_r(params->wp_x[i]) && finite_r(params->wp_y[i]) && finite_r(params->wp_z[i]) &&
             finite_r(params->wp_hold_s[i]) && (params->wp_hold_s[i] >= AP_R(0.0)) &&
             finite_r(params->wp_radius_m[i]) && (params->wp_radius_m[i] >= AP_R(0.0));
    }
    return ok;
}

ap_real_t ap_guidance_radius_of(const ap_guidance_params_t *params, uint32_t k)
{
    const ap_real_t r = params->wp_radius_m[k];
    return (r > AP_R(0.0)) ? r : params->radius_m;
}

void ap_guidance_init(const ap_guidance_params_t *params, ap_guidance_state_t *state)
{
    state->nan_count = 0U;
    state->psi_d = AP_R(0.0);
    state->depth_d = (params->n_wp > 0U) ? params->wp_z[0] : AP_R(0.0);
    ap_guidance_reset(state);
}

void ap_guidance_reset(ap_guidance_state_t *state)
{
    state->leg = 0U;
    state->x0 = AP_R(0.0);
    state->y0 = AP_R(0.0);
    state->started = false;
    state->holding = false;
    state->held_s = AP_R(0.0);
}

static void hold(const ap_guidance_state_t *state, ap_guidance_output_t *out, int32_t reached)
{
    out->psi_d = state->psi_d;
    out->depth_d = state->depth_d;
    out->leg = state->leg;
    out->reached = reached;
    out->e_m = AP_R(0.0);
    out->holding = state->holding;
}

/* the LOS heading towards wp[leg] from (x, y) into the state; returns the cross-track error */
static ap_real_t steer(const ap_guidance_params_t *params, ap_guidance_state_t *state,
                       ap_real_t x, ap_real_t y)
{
    const ap_real_t tx = params->wp_x[state->leg];
    const ap_real_t ty = params->wp_y[state->leg];
    const ap_real_t lx = tx - state->x0;
    const ap_real_t ly = ty - state->y0;
    const ap_real_t l2 = (lx * lx) + (ly * ly);
    ap_real_t alpha;
    ap_real_t e;
    if (l2 <= AP_R(1e-12)) { /* a leg of no length: straight at the target */
        alpha = ap_guidance_atan2(ty - y, tx - x);
        e = AP_R(0.0);
    } else {
        alpha = ap_guidance_atan2(ly, lx);
        e = (((-(x - state->x0)) * ly) + ((y - state->y0) * lx)) / ap_guidance_sqrt(l2);
    }
    ap_real_t psi = alpha + ap_guidance_atan((-e) / params->lookahead_m);
    if (psi >= GUIDANCE_PI) {
        psi -= GUIDANCE_TWO_PI;
    } else if (psi < -GUIDANCE_PI) {
        psi += GUIDANCE_TWO_PI;
    } else {
        /* in [-pi, pi) already */
    }
    state->psi_d = psi;
    state->depth_d = params->wp_z[state->leg];
    return e;
}

void ap_guidance_step(const ap_guidance_params_t *params, ap_guidance_state_t *state,
                      const ap_guidance_input_t *inp, ap_guidance_output_t *out, ap_real_t dt)
{
    const uint32_t n = (params->n_wp <= AP_GUIDANCE_WP_MAX) ? params->n_wp : 0U;
    if (!(finite_r(inp->x) && finite_r(inp->y) && finite_r(dt))) {
        state->nan_count = (state->nan_count < UINT32_MAX) ? (state->nan_count + 1U) : UINT32_MAX;
        hold(state, out, -1);
        out->done = state->leg >= n;
    } else {
        const ap_real_t x = inp->x;
        const ap_real_t y = inp->y;
        int32_t reached = -1;
        bool loiter = false;
        if (!state->started) {
            state->x0 = x;
            state->y0 = y;
            state->started = true;
        }
        if (state->leg < n) {
            const uint32_t k = state->leg;
            const ap_real_t dx = params->wp_x[k] - x;
            const ap_real_t dy = params->wp_y[k] - y;
            const ap_real_t r = ap_guidance_radius_of(params, k);
            const bool inside = ((dx * dx) + (dy * dy)) <= (r * r);
            const ap_real_t hold_s = params->wp_hold_s[k];
            bool advance = false;
            if (state->holding) {
                state->held_s += dt;
                advance = state->held_s >= hold_s;
            } else if (inside) {
                reached = (int32_t)k;
                if (hold_s > AP_R(0.0)) {
                    state->holding = true;
                    state->held_s = AP_R(0.0);
                } else {
                    advance = true;
                }
            } else {
                /* on the way */
            }
            if (advance) {
                state->holding = false;
                state->held_s = AP_R(0.0);
                state->x0 = params->wp_x[k];
                state->y0 = params->wp_y[k];
                state->leg += 1U;
            } else if (state->holding) {
                if (!inside) { /* loiter: straight at it outside, the last heading inside */
                    state->psi_d = ap_guidance_atan2(dy, dx);
                }
                state->depth_d = params->wp_z[k];
                loiter = true;
            } else {
                /* on the way */
            }
        }
        if (loiter) {
            hold(state, out, reached);
            out->done = false;
        } else if (state->leg >= n) {
            if (n > 0U) {
                state->depth_d = params->wp_z[n - 1U];
            }
            hold(state, out, reached);
            out->done = true;
        } else {
            const ap_real_t e = steer(params, state, x, y);
            hold(state, out, reached);
            out->e_m = e;
            out->done = false;
        }
    }
}

#endif
