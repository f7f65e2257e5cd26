/*
 * ap_guidance.h - waypoint following: lookahead-based line-of-sight guidance for heading, the
 * target's depth for depth (Fossen 2011, Ch. 10); the twin of autopilot/guidance.py, same
 * names and structure, bit for bit in the double build (tests/test_c_guidance.py).
 *
 *   leg p0 -> p1 = wp[leg],  alpha = atan2(y1 - y0, x1 - x0)
 *   e = -(x - x0) sin(alpha) + (y - y0) cos(alpha)   (as the leg's cross product / length)
 *   psi_d = wrap(alpha + atan(-e / lookahead_m)) in [-pi, pi)
 *   reached when (x_k - x)^2 + (y_k - y)^2 <= R_k^2, R_k = wp_radius_m[k] (0: radius_m);
 *   a waypoint with wp_hold_s[k] > 0 is then loitered at (the depth its own, the heading the
 *   last inside the circle, straight at the waypoint outside it) until held_s, the sum of the
 *   steps' dt since the arrival, reaches wp_hold_s[k] (MAV_CMD_NAV_LOITER_TIME, NAV_WAYPOINT
 *   param1); the next leg then starts at wp[leg]
 *
 * Units: x north, y east, z depth (down), all m; psi_d rad. The first leg starts where the
 * vehicle is at the first step; a leg of no length steers straight at its target; after the
 * last waypoint the last heading and the last waypoint's depth are held (done).
 * Non-finite input (x, y, dt): last output held, nan_count + 1, no state moved.
 * atan, atan2 and sqrt are this file's (fdlibm's atan; Newton's square root from above), from
 * + - * / and comparisons: no libm. The double and float builds only (ap_real_t of ap_math.h);
 * the fixed build has no guidance.
 */
#ifndef AP_GUIDANCE_H
#define AP_GUIDANCE_H

#include <stdbool.h>
#include <stdint.h>

#include "ap_math.h"

#define AP_GUIDANCE_WP_MAX 64U

#if defined(AP_SCALAR_DOUBLE) || defined(AP_SCALAR_FLOAT)

typedef struct {
    ap_real_t lookahead_m; /* Delta, the lookahead distance */
    ap_real_t radius_m;    /* R, the circle of acceptance */
    ap_real_t wp_x[AP_GUIDANCE_WP_MAX]; /* north, m */
    ap_real_t wp_y[AP_GUIDANCE_WP_MAX]; /* east, m */
    ap_real_t wp_z[AP_GUIDANCE_WP_MAX]; /* depth (down), m */
    ap_real_t wp_hold_s[AP_GUIDANCE_WP_MAX];   /* loiter this long once reached, s (0: none) */
    ap_real_t wp_radius_m[AP_GUIDANCE_WP_MAX]; /* circle of acceptance, m (0: radius_m) */
    uint32_t n_wp;                      /* 1..AP_GUIDANCE_WP_MAX */
} ap_guidance_params_t;

typedef struct {
    ap_real_t x; /* north, m */
    ap_real_t y; /* east, m */
} ap_guidance_input_t;

typedef struct {
    ap_real_t psi_d;   /* rad, [-pi, pi) */
    ap_real_t depth_d; /* m */
    uint32_t leg;      /* the target's index (n_wp when done) */
    int32_t reached;   /* the index of the waypoint reached at this step, else -1 */
    ap_real_t e_m;     /* cross-track error */
    bool done;
    bool holding;      /* loitering at the target (its hold time not over) */
} ap_guidance_output_t;

typedef struct {
    uint32_t leg;
    ap_real_t x0;
    ap_real_t y0;
    bool started;
    ap_real_t psi_d;
    ap_real_t depth_d;
    uint32_t nan_count;
    bool holding;     /* reached wp[leg], its hold time running */
    ap_real_t held_s; /* the time held so far, s */
} ap_guidance_state_t;

bool ap_guidance_params_valid(const ap_guidance_params_t *params);
ap_real_t ap_guidance_radius_of(const ap_guidance_params_t *params, uint32_t k);
void ap_guidance_init(const ap_guidance_params_t *params, ap_guidance_state_t *state);
void ap_guidance_reset(ap_guidance_state_t *state);
void ap_guidance_step(const ap_guidance_params_t *params, ap_guidance_state_t *state,
                      const ap_guidance_input_t *inp, ap_guidance_output_t *out, ap_real_t dt);
ap_real_t ap_guidance_atan(ap_real_t x);
ap_real_t ap_guidance_atan2(ap_real_t y, ap_real_t x);
ap_real_t ap_guidance_sqrt(ap_real_t v);

#endif

#endif /* AP_GUIDANCE_H */
