/*
 * sil_mission.h - a whole mission in one C call: the plant (generated hull kernel, RK4,
 * actuators, sensors, ocean current) and the C autopilot (ap_step) in lockstep, tick by tick,
 * exactly the loop of hil/inproc.py run_inproc with plant_server/plant.py's Plant and a
 * DirectLink. Host only (doubles); the autopilot may be any scalar build (ap_host_step
 * converts). hil/sil/mission.py fills the structs and reads the record.
 */
#ifndef SIL_MISSION_H
#define SIL_MISSION_H

#include <stdint.h>

#include "ap_autopilot.h"

#define SIL_OK 0
#define SIL_NONFINITE 1 /* the plant state became non-finite: n_done = ticks flown */
#define SIL_SINGULAR 2  /* |theta| reached 89 deg in an RK4 stage: err_value = theta */

typedef struct {
    double dt;           /* the control tick, s */
    int32_t substeps;    /* RK4 steps per tick */
    int32_t n_ticks;
    int32_t actuator_dynamics; /* 0: ideal actuators (actuators_follow) */
    double fin_max_rad;
    double fin_rate_max_rad_s;
    double thrust_tau_s;
    double x_prop_min_n;
    double x_prop_max_n;
    double k_prop_tau_s;
    double k_prop_max_nm;
    double dist_amp_rad;  /* rudder disturbance amp sin(2 pi f t) at the hull */
    double dist_freq_hz;
    int32_t has_fin_bias; /* PlantOptions.fin_bias_rad != (0, 0): added to the fin commands */
    double fin_bias_s_rad;
    double fin_bias_r_rad;
    int32_t has_noise;    /* SensorNoise.active: noise[] holds the scaled draws */
    double noise_bias[12];
    int32_t has_current;  /* CurrentOptions.active */
    int32_t current_varying;
    double current_speed_m_s;
    double current_direction_rad;
    double gm_a;
    double gm_b_speed;
    double gm_b_direction;
} sil_options_t;

typedef struct {
    double *state;      /* (n_ticks + 1) x 12 */
    double *cmd;        /* n_ticks x 4 */
    double *gamma;      /* n_ticks x 4 */
    double *ref;        /* n_ticks x 3: u_ref depth_ref psi_ref */
    int8_t *depth_mode; /* n_ticks */
    double *sigma;      /* n_ticks */
    double *current;    /* n_ticks x 3 (NED) or NULL */
} sil_record_t;

/* Fly o->n_ticks ticks from x0[12]. k: the hull coefficients (plant_server.kernel
 * coefficients); noise: n_ticks x 12 scaled sensor noise (NULL without); gm_draws:
 * n_ticks x 2 standard normals of the current (NULL unless varying). Returns SIL_*;
 * *n_done: ticks recorded; *err_value: theta at SIL_SINGULAR. */
int32_t sil_run(const double *k, const sil_options_t *o, const ap_params_t *ap,
                ap_state_t *st, const double *x0, const double *noise,
                const double *gm_draws, const sil_record_t *rec, int32_t *n_done,
                double *err_value);

/* The generated hull kernel (plant_server/kernel.py c_source). */
int tork_rhs(const double *k, const double *s, const double *g_in, double *out);
int tork_rhs_current(const double *k, const double *s, const double *g_in, const double *c,
                     double *out);

/* One RK4 step as plant_server.model.rk4_step (c NULL: no current); 0 or 1 (singular). */
int32_t sil_rk4(const double *k, const double *s, const double *g, const double *c, double h,
                double *out, double *err_value);

#endif /* SIL_MISSION_H */
