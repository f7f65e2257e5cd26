/*
 * ap_math.h - sin, cos, tanh and fmod from + - * /, comparisons and integers alone: the same
 * bits on every CPU, compiler and C library (no libm), for the double and float builds.
 *
 * The double build's functions are the twins of autopilot/controllers/detmath.py, bit for bit
 * (tests/test_detmath.py replays both); the float build runs the same algorithms with
 * single-precision constants, so that it gives the same bits on the host and on the Cortex-M4
 * (its image links no libm). The Q16.16 build has its own functions (ap_fix.h). Algorithms
 * (fdlibm's; ap_math.c): kernels on [-pi/4, pi/4], Cody-Waite reduction with pi/2 in three
 * parts, Payne-Hanek with exact integers beyond 2^20 pi/2 (2^7 pi/2 in float), tanh from
 * expm1 with a double-double quotient below 1.
 *
 * Accuracy (firmware_c/tests/test_math.c, tests/test_detmath.py): double sin, cos < 1 ulp,
 * tanh < 1 ulp; float < 1 ulp of the float nearest the true value; fmod exact.
 * Special values: sin(+-0) = +-0, cos(0) = 1, tanh(+-0) = +-0, tanh(+-inf) = +-1; sin, cos of
 * +-inf and of NaN give NaN; fmod(a, m) is C's fmod: NaN for a infinite, m zero or either
 * NaN, a for m infinite. No function reads or sets errno or the floating-point flags'
 * meaning beyond IEEE 754's defaults, and none keeps state.
 */
#ifndef AP_MATH_H
#define AP_MATH_H

#if defined(AP_SCALAR_DOUBLE)
typedef double ap_real_t;
#elif defined(AP_SCALAR_FLOAT)
typedef float ap_real_t;
#else
/* the fixed-point build has no use for these */
#endif

#if defined(AP_SCALAR_DOUBLE) || defined(AP_SCALAR_FLOAT)
ap_real_t ap_math_sin(ap_real_t x);
ap_real_t ap_math_cos(ap_real_t x);
ap_real_t ap_math_tanh(ap_real_t x);
ap_real_t ap_math_fmod(ap_real_t a, ap_real_t m);
#endif

#endif /* AP_MATH_H */
