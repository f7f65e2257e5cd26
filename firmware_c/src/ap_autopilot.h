/*
 * ap_autopilot.h - one autopilot tick, no I/O: the twin of autopilot.Autopilot
 * (autopilot/core.py, step_values).
 *
 *   ap_step(params, state, in, out):  in = {t_s, [x y z phi theta psi u v w p q r]} (SI, rad)
 *                                           + the actuator feedback (has_measured, measured[4])
 *                                     out = {X_prop, K_prop, delta_s, delta_r, four fins}
 *
 * One tick, in the order of the Python mirror:
 *   1. failsafe: while mode == FAILSAFE the output is the safe setting (everything zero, fins
 *      neutral), telemetry.gamma likewise; nothing else changes (ticks does not count).
 *   2. restart: a t_s below the previous one (ap_lt: never for non-finite times) means the
 *      plant restarted: restarts + 1 and ap_reset().
 *   3. envelope failsafe (issue 14; Autopilot.envelope_cause): t_start = the first tick's t_s
 *      since the last reset; a sensed z > fs_depth_max_m (AP_FAILSAFE_DEPTH_LIMIT), |theta| >
 *      fs_pitch_max_rad (PITCH_LIMIT), or u < fs_speed_min_m_s while z > AP_SUBMERGED_M and
 *      t_s - t_start >= fs_grace_s (SPEED_LOW) enters the failsafe with that cause: this tick
 *      already gives the safe setting (ticks does not count it). Only finite values are
 *      compared: a non-finite one never trips it (the controllers count it).
 *   3a. plausibility (Autopilot.step_values, autopilot.core.implausible_state): a state
 *      that moved since the previous tick (prev, prev_t; forgotten on reset) further than
 *      AP_PLAUSIBLE_RATE * (t_s - prev_t) + AP_PLAUSIBLE_TOL (heading the shorter way round;
 *      finite values, t_s >= prev_t) enters the failsafe with AP_FAILSAFE_SENSOR_IMPLAUSIBLE
 *      (implausible_count + 1, implausible_index = the state); the safe setting this tick.
 *      A tick on which no state moved further than AP_PLAUSIBLE_TOL (the limit of 0 s, below
 *      every other) passes on that screen alone: one comparison per state on the target.
 *   3b. mode RUNNING, ticks + 1 (saturating); reference = schedule at t_s, or the set point
 *      of ap_set_reference while one is set (segment 0; the waypoint guidance's heading and
 *      depth per tick: autopilot/gcs/waypoints.py).
 *   4. surge reference ramp: u_ref starts at the first tick's measured u (0 if non-finite) and
 *      moves toward the schedule's u_d by at most u_ref_step_max = surge_accel_max_m_s2 * dt
 *      per tick; u_ref_dot = du / dt is the feedforward of (4.8). The ramp runs in the
 *      integrator format (ap_scalar.h): 0.0025 m/s is 163.84 LSB of Q16.16, and a ramp in
 *      Q16.16 would end a tick early with a 4.7 N feedforward step.
 *   5. actuator feedback (Autopilot.measured_limits): with has_measured, what the measured thrust and
 *      stern plane cannot do (ap_actuator_limited against the previous tick's command, the
 *      measured value itself on the first tick after a reset, with the selected surge unit's
 *      x_prop limits and the depth unit's delta_max, thresholds thrust_lag_max_n and
 *      fin_lag_max_rad); without it, or where a measured value is not finite, nothing is
 *      limited and the tick is exactly as it was before feedback existed. measured[1]
 *      (K_prop) and measured[3] (delta_r) feed no integrator and are not read.
 *   6. the selected controllers (Table 7.1 by default; params.surge/depth/heading select the
 *      alternatives) with dt = params.dt: surge(u_ref, u_ref_dot, u, thrust limited up/down),
 *      roll(phi, p), depth(z, depth_d, theta, q, w, u, delta_s limited up/down),
 *      heading(psi, psi_d, 0, v, r). Each saturates at its limit and handles non-finite input
 *      itself (last output held, its nan_count + 1).
 *   7. a command that came out non-finite (absurd finite inputs overflowing in a
 *      controller, e.g. w = -1e156; found by fuzzing) enters the failsafe with
 *      AP_FAILSAFE_NONFINITE and gives the safe setting (telemetry other than gamma kept);
 *      else the fin mixer (ap_mixer.h), the telemetry, and the command kept for step 5.
 *
 * Gains are designed in Python (autopilot/design.py) and arrive in ap_params_t (the binding
 * fills it; firmware_c/generated/ap_defaults_table_7_2.c is the target's copy). ap_params_t,
 * the selector values (AP_SURGE_*, AP_DEPTH_*, AP_HEADING_*), AP_MODE_*, AP_FAILSAFE_* and the
 * parameter ranges are generated from the controller registry, the parameter table and the
 * DBC (firmware_c/generated/ap_registry.h, firmware_c/tools/gen_registry.py). No heap, no
 * globals, no recursion; the loops are the schedule's (AP_MAX_SEGMENTS) and the range check's.
 */
#ifndef AP_AUTOPILOT_H
#define AP_AUTOPILOT_H

#include "ap_mixer.h"
#include "ap_reference.h"
#include "ap_registry.h" /* generated: modes, causes, selectors, ranges, ap_params_t */

#define AP_N_STATES 12U
/* m: the envelope's minimum-speed check holds deeper than this (autopilot.core.SUBMERGED_M) */
#define AP_SUBMERGED_M AP_C(1.0)
#define AP_N_GAMMA 4U

/* state indices, plant_server.model's order */
#define AP_X 0U
#define AP_Y 1U
#define AP_Z 2U
#define AP_PHI 3U
#define AP_THETA 4U
#define AP_PSI 5U
#define AP_U 6U
#define AP_V 7U
#define AP_W 8U
#define AP_P 9U
#define AP_Q 10U
#define AP_R 11U

/* ap_params_check results */
#define AP_OK 0
#define AP_ERR_SCHEDULE_COUNT 1
#define AP_ERR_SCHEDULE_NONFINITE 2
#define AP_ERR_SCHEDULE_ORDER 3
#define AP_ERR_DT 4
#define AP_ERR_ACCEL 5
#define AP_ERR_CHOICE 6
#define AP_ERR_RANGE 7

typedef struct {
    ap_scalar_t t_s;
    ap_scalar_t state[AP_N_STATES];
    bool has_measured; /* false: no actuator feedback (measured is not read) */
    /* X_prop K_prop delta_s delta_r as the actuators delivered them (THR_Feedback, and
     * FIN_Feedback unmixed; the latest received); a non-finite value: unknown */
    ap_scalar_t measured[AP_N_GAMMA];
} ap_input_t;

typedef struct {
    ap_scalar_t x_prop_n;
    ap_scalar_t k_prop_nm;
    ap_scalar_t delta_s;
    ap_scalar_t delta_r;
    ap_fin_command_t fins;
} ap_output_t;

/* autopilot.core.Telemetry: what the last tick computed */
typedef struct {
    ap_scalar_t t_s;
    ap_scalar_t u_ref;
    ap_scalar_t u_ref_dot;
    ap_scalar_t depth_ref;
    ap_scalar_t psi_ref;
    uint32_t segment;
    ap_scalar_t theta_d;
    int32_t depth_mode;
    ap_scalar_t sigma;
    bool saturated_surge;
    bool saturated_roll;
    bool saturated_depth;
    bool saturated_heading;
    bool limited_x_prop_up; /* step 5's flags handed to the units */
    bool limited_x_prop_down;
    bool limited_delta_s_up;
    bool limited_delta_s_down;
    ap_scalar_t gamma[AP_N_GAMMA]; /* Gamma (eq. 3.73): X_prop K_prop delta_s delta_r */
} ap_telemetry_t;

typedef struct {
    int32_t mode;           /* AP_MODE_* */
    int32_t failsafe_cause; /* AP_FAILSAFE_* */
    uint32_t ticks;
    uint32_t restarts;
    bool has_t_prev;
    ap_scalar_t t_prev;
    bool has_t_start; /* the envelope's grace starts at t_start, the first tick since reset */
    ap_scalar_t t_start;
    bool has_prev; /* the previous tick's sensed state, for the plausibility check */
    ap_scalar_t prev_t;
    ap_scalar_t prev[AP_N_STATES];
    uint32_t implausible_count;
    int32_t implausible_index; /* the state that last jumped (AP_X ...), -1: none */
    bool has_u_ref;
    ap_integ_t u_ref; /* m/s, the ramped surge reference */
    bool has_last_command;
    ap_scalar_t last_command[AP_N_GAMMA]; /* the previous tick's output, for step 5 */
    ap_surge_fl_state_t surge_fl;
    ap_surge_p_state_t surge_p;
    ap_roll_state_t roll;
    ap_depth_switched_state_t depth_switched;
    ap_depth_cascaded_state_t depth_cascaded;
    ap_heading_sims_state_t heading_sims;
    ap_heading_cascaded_state_t heading_cascaded;
    ap_telemetry_t telemetry;
    bool has_reference;       /* ap_set_reference's set point replaces the schedule */
    ap_reference_t reference; /* u_d m/s, depth_d m, psi_d rad; segment 0 */
} ap_state_t;

/* AP_OK when params can be flown: the schedule (ap_schedule_check), dt > 0,
 * surge_accel_max_m_s2 > 0, u_ref_step_max > 0, known controller choices
 * (ap_params_choices_known), and every parameter ap_params_t carries unchanged finite and in
 * the range of the parameter table (ap_params_out_of_range, AP_ERR_RANGE: which one it names). */
int32_t ap_params_check(const ap_params_t *params);

/* A fresh autopilot: mode INIT, every counter and controller state zero. */
void ap_init(const ap_params_t *params, ap_state_t *state);

/* Autopilot.reset: controllers reset (counters kept), no previous time, no ramp, mode INIT. */
void ap_reset(ap_state_t *state);

/* Autopilot.enter_failsafe / clear_failsafe (clearing resets the controllers). */
void ap_enter_failsafe(ap_state_t *state, int32_t cause);
void ap_clear_failsafe(ap_state_t *state);

/* The reference of the next ticks, instead of the schedule's (step 3b): surge speed u_d
 * (m/s), depth depth_d (m, down) and heading psi_d (rad), e.g. the waypoint guidance's per
 * tick; kept by ap_reset and ap_clear_failsafe (the mission's, not the controllers'), until
 * ap_clear_reference. Non-finite values: refused (false), the reference unchanged. */
bool ap_set_reference(ap_state_t *state, ap_scalar_t u_d, ap_scalar_t depth_d,
                      ap_scalar_t psi_d);

/* Back to the schedule's reference (ap_init starts so). */
void ap_clear_reference(ap_state_t *state);

/* One tick (see the top of this file). */
void ap_step(const ap_params_t *params, ap_state_t *state, const ap_input_t *in,
             ap_output_t *out);

/* Autopilot.nan_count: the sum over the selected controllers (saturating). */
uint32_t ap_nan_count(const ap_params_t *params, const ap_state_t *state);

#endif /* AP_AUTOPILOT_H */
