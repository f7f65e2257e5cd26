/*
 * ap_tolerances.h - how closely each build must follow the Python mirror on the golden
 * vectors; the one copy of these numbers (tests/test_firmware_parity.py reads this file).
 *
 * double: |c - py| <= 1e-12 * scale; float: |c - py| <= 1e-5 * scale, where the scale is the
 * output's limit (X_prop 20 N, K_prop 2 N m, fins 15 deg) or the telemetry's natural range.
 * fixed: the absolute bounds derived from the Q16.16 resolution in firmware_c/README.md
 * ("Fixed-point error bounds"), which also lists the worst errors measured.
 */
#ifndef AP_TOLERANCES_H
#define AP_TOLERANCES_H

/* scales */
#define AP_SCALE_X_PROP 20.0       /* N, max(|x_prop_min_n|, x_prop_max_n) */
#define AP_SCALE_K_PROP 2.0        /* N m, k_prop_max_nm */
#define AP_SCALE_DELTA_S 0.2617993877991494 /* rad, fin_max_rad */
#define AP_SCALE_DELTA_R 0.2617993877991494 /* rad, fin_max_rad */
#define AP_SCALE_U_REF 3.0         /* m/s, the schedule's speed bound */
#define AP_SCALE_U_REF_DOT 0.6361    /* m/s^2, the acceleration the thrust limit buys: 20 N b_u */
#define AP_SCALE_DEPTH_REF 100.0   /* m, the schedule's depth bound */
#define AP_SCALE_PSI_REF 3.141592653589793 /* rad */
#define AP_SCALE_THETA_D 0.3490658503988659 /* rad, theta_bar */
#define AP_SCALE_SIGMA 0.1         /* the SIMS boundary layer phi */

/* relative tolerances of the floating-point builds */
#define AP_REL_DOUBLE 1e-12
#define AP_REL_FLOAT 1e-5

/* absolute bounds of the fixed build: the running-error analysis of firmware_c/tools/
 * fixed_bounds.py along the recorded missions, rounded up (README.md, "Fixed-point error
 * bounds"; tests/test_firmware_parity.py checks they are that analysis' numbers) */
#define AP_FIXED_X_PROP 8.4e-2
#define AP_FIXED_K_PROP 3.9e-4
#define AP_FIXED_DELTA_S 2.7e-4
#define AP_FIXED_DELTA_R 2.5e-4
#define AP_FIXED_U_REF 1.6e-5
#define AP_FIXED_U_REF_DOT 1.6e-3
#define AP_FIXED_DEPTH_REF 7.7e-6
#define AP_FIXED_PSI_REF 7.7e-6
#define AP_FIXED_THETA_D 4.4e-5
#define AP_FIXED_SIGMA 4.7e-5

#if defined(AP_SCALAR_DOUBLE)
#define AP_TOL(name) (AP_REL_DOUBLE * AP_SCALE_##name)
#elif defined(AP_SCALAR_FLOAT)
#define AP_TOL(name) (AP_REL_FLOAT * AP_SCALE_##name)
#else
#define AP_TOL(name) (AP_FIXED_##name)
#endif

#endif /* AP_TOLERANCES_H */
