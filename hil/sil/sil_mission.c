/* sil_mission.c - the mission loop of sil_mission.h. Every line mirrors a Python line of
 * hil/inproc.py, plant_server/plant.py, plant_server/actuators.py, plant_server/current.py or
 * plant_server/model.py (rk4_step), in the same order of operations, so that with the same
 * libm the trajectory is the Python one (tests/test_sil.py). */
#include "sil_mission.h"

#include <math.h>
#include <stddef.h>

#include "host/ap_host.h"

#define SIL_PI 3.141592653589793

static double clip(double x, double lo, double hi)
{
    return (x < lo) ? lo : ((x > hi) ? hi : x);
}

static double fin_servo_step(double delta, double cmd, double dt, double fmax, double rate)
{
    if (!isfinite(cmd)) {
        return delta;
    }
    const double target = clip(cmd, -fmax, fmax);
    const double max_move = rate * dt;
    return clip(delta + clip(target - delta, -max_move, max_move), -fmax, fmax);
}

static double lag_step(double y, double cmd, double dt, double tau, double lo, double hi)
{
    if (!isfinite(cmd)) {
        return y;
    }
    const double alpha = -expm1(-dt / tau);
    return clip(y + alpha * (clip(cmd, lo, hi) - y), lo, hi);
}

/* Python's float %: the sign of the divisor */
static double py_mod(double x, double y)
{
    double m = fmod(x, y);
    if (m != 0.0) {
        if ((y < 0.0) != (m < 0.0)) {
            m += y;
        }
    } else {
        m = copysign(0.0, y);
    }
    return m;
}

static int eval(const double *k, const double *s, const double *g, const double *c, double *out)
{
    return (c == NULL) ? tork_rhs(k, s, g, out) : tork_rhs_current(k, s, g, c, out);
}

int32_t sil_rk4(const double *k, const double *s, const double *g, const double *c, double h,
                double *out, double *err_value)
{
    double k1[12], k2[12], k3[12], k4[12], tmp[12];
    const double h2 = 0.5 * h;
    if (eval(k, s, g, c, k1) != 0) {
        *err_value = k1[0];
        return 1;
    }
    for (int i = 0; i < 12; ++i) {
        tmp[i] = s[i] + h2 * k1[i];
    }
    if (eval(k, tmp, g, c, k2) != 0) {
        *err_value = k2[0];
        return 1;
    }
    for (int i = 0; i < 12; ++i) {
        tmp[i] = s[i] + h2 * k2[i];
    }
    if (eval(k, tmp, g, c, k3) != 0) {
        *err_value = k3[0];
        return 1;
    }
    for (int i = 0; i < 12; ++i) {
        tmp[i] = s[i] + h * k3[i];
    }
    if (eval(k, tmp, g, c, k4) != 0) {
        *err_value = k4[0];
        return 1;
    }
    const double h6 = h / 6.0;
    for (int i = 0; i < 12; ++i) {
        out[i] = s[i] + h6 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
    }
    return 0;
}

/* actuator outputs: upper lower port stbd (rad), X_prop (N), K_prop (N m) */
typedef struct {
    double a[6];
} act_t;

/* plant.current_sway: the y row of J1(eta)^T v_c^n */
static double current_sway(const double *s, const double *c)
{
    const double cf = cos(s[3]), sf = sin(s[3]);
    const double st = sin(s[4]);
    const double cp = cos(s[5]), sp = sin(s[5]);
    return (sf * st * cp - cf * sp) * c[0] + (sf * st * sp + cf * cp) * c[1];
}

/* Plant.gamma_of */
static void gamma_of(const sil_options_t *o, const act_t *act, double t_s, double *g)
{
    double dr = 0.5 * (act->a[0] + act->a[1]);
    const double ds = 0.5 * (act->a[2] + act->a[3]);
    if (o->dist_amp_rad != 0.0) {
        dr += o->dist_amp_rad * sin(2.0 * SIL_PI * o->dist_freq_hz * t_s);
    }
    g[0] = act->a[4];
    g[1] = act->a[5];
    g[2] = ds;
    g[3] = dr;
}

static void actuators_advance(const sil_options_t *o, act_t *act, const double *cmd, double h)
{
    if (o->actuator_dynamics) {
        for (int i = 0; i < 4; ++i) {
            act->a[i] = fin_servo_step(act->a[i], cmd[i], h, o->fin_max_rad,
                                       o->fin_rate_max_rad_s);
        }
        act->a[4] = lag_step(act->a[4], cmd[4], h, o->thrust_tau_s, o->x_prop_min_n,
                             o->x_prop_max_n);
        act->a[5] = lag_step(act->a[5], cmd[5], h, o->k_prop_tau_s, -o->k_prop_max_nm,
                             o->k_prop_max_nm);
    } else {
        for (int i = 0; i < 6; ++i) {
            act->a[i] = isfinite(cmd[i]) ? cmd[i] : act->a[i];
        }
    }
}

int32_t sil_run(const double *k, const sil_options_t *o, const ap_params_t *ap,
                ap_state_t *st, const double *x0, const double *noise,
                const double *gm_draws, const sil_record_t *rec, int32_t *n_done,
                double *err_value)
{
    double s[12], seen[12], out[8], cmd[6], g[4], tm[AP_HOST_N_TELEMETRY], c[3];
    act_t act = {{0.0, 0.0, 0.0, 0.0, 0.0, 0.0}};
    double t_s = 0.0; /* Plant.t_s */
    double d_speed = 0.0, d_dir = 0.0;
    const int32_t n = o->n_ticks;
    const double h = o->dt / (double)o->substeps;
    for (int i = 0; i < 12; ++i) {
        s[i] = x0[i];
        rec->state[i] = s[i];
    }
    for (int32_t tick = 0; tick < n; ++tick) {
        const double t_k = (double)tick * o->dt;
        /* DirectLink.to_autopilot: Plant.sensors() */
        for (int i = 0; i < 12; ++i) {
            seen[i] = s[i];
        }
        if (o->has_noise) {
            const double *nz = noise + (size_t)tick * 12U;
            for (int i = 0; i < 12; ++i) {
                seen[i] = s[i] + o->noise_bias[i] + nz[i];
            }
        }
        seen[5] = py_mod(seen[5] + SIL_PI, 2.0 * SIL_PI) - SIL_PI;
        const double *cur = NULL; /* CurrentProcess.ned(): the current this tick holds */
        if (o->has_current) {
            const double speed = o->current_speed_m_s + d_speed;
            const double dir = o->current_direction_rad + d_dir;
            c[0] = speed * cos(dir);
            c[1] = speed * sin(dir);
            c[2] = 0.0;
            cur = c;
            /* the sway through the water (plant.current_sway) */
            seen[7] = seen[7] - current_sway(s, c);
        }
        ap_host_step(ap, st, t_k, seen, NULL, out);
        /* ActuatorCommand.from_gamma: upper = lower = delta_r, port = stbd = delta_s */
        cmd[0] = out[3];
        cmd[1] = out[3];
        cmd[2] = out[2];
        cmd[3] = out[2];
        cmd[4] = out[0];
        cmd[5] = out[1];
        if (o->has_fin_bias) { /* Plant.command: servo zero offsets */
            cmd[0] = cmd[0] + o->fin_bias_r_rad;
            cmd[1] = cmd[1] + o->fin_bias_r_rad;
            cmd[2] = cmd[2] + o->fin_bias_s_rad;
            cmd[3] = cmd[3] + o->fin_bias_s_rad;
        }
        gamma_of(o, &act, t_s, rec->gamma + (size_t)tick * 4U);
        /* Plant.advance */
        if (cur != NULL) {
            if (rec->current != NULL) {
                for (int i = 0; i < 3; ++i) {
                    rec->current[(size_t)tick * 3U + (size_t)i] = c[i];
                }
            }
        }
        for (int32_t sub = 0; sub < o->substeps; ++sub) {
            double next[12];
            actuators_advance(o, &act, cmd, h);
            gamma_of(o, &act, t_s, g);
            if (sil_rk4(k, s, g, cur, h, next, err_value) != 0) {
                *n_done = tick;
                return SIL_SINGULAR;
            }
            for (int i = 0; i < 12; ++i) {
                s[i] = next[i];
            }
            t_s += h;
        }
        if (o->has_current && o->current_varying) {
            const double *z = gm_draws + (size_t)tick * 2U;
            d_speed = o->gm_a * d_speed + o->gm_b_speed * z[0];
            d_dir = o->gm_a * d_dir + o->gm_b_direction * z[1];
        }
        /* the record */
        for (int i = 0; i < 12; ++i) {
            rec->state[(size_t)(tick + 1) * 12U + (size_t)i] = s[i];
        }
        for (int i = 0; i < 4; ++i) {
            rec->cmd[(size_t)tick * 4U + (size_t)i] = out[i];
        }
        ap_host_telemetry(st, tm);
        rec->ref[(size_t)tick * 3U] = tm[1];
        rec->ref[(size_t)tick * 3U + 1U] = tm[3];
        rec->ref[(size_t)tick * 3U + 2U] = tm[4];
        rec->depth_mode[tick] = (int8_t)tm[7];
        rec->sigma[tick] = tm[8];
        for (int i = 0; i < 12; ++i) {
            if (!isfinite(s[i])) {
                *n_done = tick + 1;
                return SIL_NONFINITE;
            }
        }
    }
    *n_done = n;
    return SIL_OK;
}
