/*
 * ap_scalar.h - the one scalar type that selects the build, and its arithmetic.
 *
 * Define exactly one of
 *   AP_SCALAR_DOUBLE  ap_scalar_t = double   IEEE binary64, sin, cos, tanh and fmod of
 *                                            ap_math.h (no libm); the twin of the Python
 *                                            mirror, bit for bit, on any CPU
 *   AP_SCALAR_FLOAT   ap_scalar_t = float    binary32 for an FPU target (Cortex-M4F), the same
 *                                            ap_math.h algorithms in single precision (no libm)
 *   AP_SCALAR_FIXED   ap_scalar_t = int32_t  Q16.16 (ap_fix.h): saturating, no libm, no FPU
 *
 * AP_C(x) / AP_INTEG_C(x): a constant from a floating literal in the scalar / integrator
 * format, for constant expressions and initializers (folded at compile time).
 *
 * Every controller is written once against this interface, in the expression order of its
 * Python twin: ap_add(ap_mul(a, b), c) is Python's a * b + c. With -ffp-contract=off (no
 * fused multiply-add) the double build then rounds exactly as CPython does.
 *
 * ap_integ_t is the integrator format (integrators and the surge reference ramp): double for
 * the double build (Python's own arithmetic), a compensated float pair (hi + lo, ~48 bits)
 * for float, and the exact Q32.32 accumulator of ap_fix.h for fixed point, so that a per-tick
 * increment such as err * dt or 0.0025 m/s never rounds away. Operations: ap_integ_zero,
 * _from (scalar), _value (to scalar, rounded), _add (acc + err * dt), _sum, _sub, _neg, _lt,
 * _div (by a scalar, to a scalar).
 *
 * Non-finite values: ap_is_finite() is isfinite() for double and float, and "is not
 * AP_FIX_NAN" for fixed point (ap_fix.h). ap_lt() is "<" with IEEE semantics (false when
 * either side is not finite) in every build; controllers compare finite values only.
 * ap_apart(a, b, m) (m finite, >= 0) is ap_lt(m, ap_abs(ap_sub(a, b))) for finite a and b, in
 * fewer instructions (fixed: the exact distance in unsigned 32 bits); for a non-finite a or b
 * either answer, so it only screens values that are then checked exactly.
 */
#ifndef AP_SCALAR_H
#define AP_SCALAR_H

#include <stdbool.h>
#include <stdint.h>
#if defined(AP_SCALAR_FIXED)
#include "ap_fix.h"
#else
#include <math.h> /* fabs and isfinite only, which compile to instructions */
#include "ap_math.h"
#endif

#if defined(AP_SCALAR_DOUBLE)
#if defined(AP_SCALAR_FLOAT) || defined(AP_SCALAR_FIXED)
#error "define exactly one of AP_SCALAR_DOUBLE, AP_SCALAR_FLOAT, AP_SCALAR_FIXED"
#endif

typedef double ap_scalar_t;
typedef double ap_integ_t;
#define AP_SCALAR_NAME "double"
#define AP_C(x) (x)
#define AP_INTEG_C(x) (x)

static inline ap_scalar_t ap_abs(ap_scalar_t a) { return fabs(a); }
static inline bool ap_apart(ap_scalar_t a, ap_scalar_t b, ap_scalar_t m) { return m < fabs(a - b); }
static inline ap_integ_t ap_integ_zero(void) { return 0.0; }
static inline ap_integ_t ap_integ_from(ap_scalar_t x) { return x; }
static inline ap_scalar_t ap_integ_value(ap_integ_t acc) { return acc; }
static inline ap_integ_t ap_integ_add(ap_integ_t acc, ap_scalar_t err, ap_scalar_t dt)
{
    return acc + (err * dt);
}
static inline ap_integ_t ap_integ_sum(ap_integ_t a, ap_integ_t b) { return a + b; }
static inline ap_integ_t ap_integ_sub(ap_integ_t a, ap_integ_t b) { return a - b; }
static inline ap_integ_t ap_integ_neg(ap_integ_t a) { return -a; }
static inline bool ap_integ_lt(ap_integ_t a, ap_integ_t b) { return a < b; }
static inline ap_scalar_t ap_integ_div(ap_integ_t a, ap_scalar_t b) { return a / b; }

#elif defined(AP_SCALAR_FLOAT)
#if defined(AP_SCALAR_FIXED)
#error "define exactly one of AP_SCALAR_DOUBLE, AP_SCALAR_FLOAT, AP_SCALAR_FIXED"
#endif

typedef float ap_scalar_t;
/* a float and its rounding error: compensated (two-sum) accumulation, ~48 bits */
typedef struct {
    float hi;
    float lo;
} ap_integ_t;
#define AP_SCALAR_NAME "float"
#define AP_C(x) ((float)(x))
#define AP_INTEG_C(x) {(float)(x), (float)((x) - (double)(float)(x))}

static inline ap_scalar_t ap_abs(ap_scalar_t a) { return fabsf(a); }
static inline bool ap_apart(ap_scalar_t a, ap_scalar_t b, ap_scalar_t m)
{
    return m < fabsf(a - b);
}
static inline ap_integ_t ap_integ_zero(void)
{
    const ap_integ_t r = {0.0f, 0.0f};
    return r;
}
static inline ap_integ_t ap_integ_from(ap_scalar_t x)
{
    const ap_integ_t r = {x, 0.0f};
    return r;
}
static inline ap_scalar_t ap_integ_value(ap_integ_t acc) { return acc.hi + acc.lo; }
/* (a.hi + a.lo) + (b.hi + b.lo): Knuth's two-sum of the high parts (exact without fused
 * multiply-add, -ffp-contract=off), the low parts added, then renormalised */
static inline ap_integ_t ap_integ_sum(ap_integ_t a, ap_integ_t b)
{
    const float s = a.hi + b.hi;
    const float bb = s - a.hi;
    const float err = (a.hi - (s - bb)) + (b.hi - bb);
    const float lo = (err + a.lo) + b.lo;
    const float hi = s + lo;
    const ap_integ_t r = {hi, lo - (hi - s)};
    return r;
}
static inline ap_integ_t ap_integ_neg(ap_integ_t a)
{
    const ap_integ_t r = {-a.hi, -a.lo};
    return r;
}
static inline ap_integ_t ap_integ_sub(ap_integ_t a, ap_integ_t b)
{
    return ap_integ_sum(a, ap_integ_neg(b));
}
static inline ap_integ_t ap_integ_add(ap_integ_t acc, ap_scalar_t err, ap_scalar_t dt)
{
    return ap_integ_sum(acc, ap_integ_from(err * dt));
}
static inline bool ap_integ_lt(ap_integ_t a, ap_integ_t b)
{
    return (a.hi < b.hi) || ((a.hi == b.hi) && (a.lo < b.lo));
}
static inline ap_scalar_t ap_integ_div(ap_integ_t a, ap_scalar_t b) { return ap_integ_value(a) / b; }

#elif defined(AP_SCALAR_FIXED)

typedef ap_fix_t ap_scalar_t;
typedef ap_fix_acc_t ap_integ_t;
#define AP_SCALAR_NAME "fixed"
#define AP_C(x) AP_FIX_C(x)
#define AP_INTEG_C(x) AP_FIX_ACC_C(x)

static inline ap_scalar_t ap_add(ap_scalar_t a, ap_scalar_t b) { return ap_fix_add(a, b); }
static inline ap_scalar_t ap_sub(ap_scalar_t a, ap_scalar_t b) { return ap_fix_sub(a, b); }
static inline ap_scalar_t ap_mul(ap_scalar_t a, ap_scalar_t b) { return ap_fix_mul(a, b); }
static inline ap_scalar_t ap_div(ap_scalar_t a, ap_scalar_t b) { return ap_fix_div(a, b); }
static inline ap_scalar_t ap_neg(ap_scalar_t a) { return ap_fix_neg(a); }
static inline ap_scalar_t ap_abs(ap_scalar_t a) { return ap_fix_abs(a); }
static inline ap_scalar_t ap_sin(ap_scalar_t a) { return ap_fix_sin(a); }
static inline ap_scalar_t ap_cos(ap_scalar_t a) { return ap_fix_cos(a); }
static inline ap_scalar_t ap_tanh(ap_scalar_t a) { return ap_fix_tanh(a); }
static inline ap_scalar_t ap_fmod(ap_scalar_t a, ap_scalar_t m)
{
    /* only used with m > 0 and finite a, where the floored and truncated results differ by m
     * for a < 0; ap_mod_floor (ap_common.c) folds that back */
    ap_scalar_t r = a;
    if (m > 0) {
        r = a % m;
    }
    return r;
}
static inline bool ap_is_finite(ap_scalar_t a) { return a != AP_FIX_NAN; }
static inline bool ap_lt(ap_scalar_t a, ap_scalar_t b)
{
    return (a != AP_FIX_NAN) && (b != AP_FIX_NAN) && (a < b);
}
/* the exact distance in 32 unsigned bits (no saturation, no 64-bit arithmetic) */
static inline bool ap_apart(ap_scalar_t a, ap_scalar_t b, ap_scalar_t m)
{
    const uint32_t d = (a >= b) ? ((uint32_t)a - (uint32_t)b) : ((uint32_t)b - (uint32_t)a);
    return d > (uint32_t)m;
}
static inline ap_integ_t ap_integ_zero(void) { return 0; }
static inline ap_integ_t ap_integ_from(ap_scalar_t x) { return (ap_fix_acc_t)x * AP_FIX_ONE; }
static inline ap_scalar_t ap_integ_value(ap_integ_t acc) { return ap_fix_acc_value(acc); }
static inline ap_integ_t ap_integ_add(ap_integ_t acc, ap_scalar_t err, ap_scalar_t dt)
{
    return ap_fix_acc_mac(acc, err, dt);
}
static inline ap_integ_t ap_integ_sum(ap_integ_t a, ap_integ_t b) { return ap_fix_acc_add(a, b); }
static inline ap_integ_t ap_integ_neg(ap_integ_t a) { return -a; } /* |a| <= 2^63 - 1 */
static inline ap_integ_t ap_integ_sub(ap_integ_t a, ap_integ_t b)
{
    return ap_fix_acc_add(a, -b);
}
static inline bool ap_integ_lt(ap_integ_t a, ap_integ_t b) { return a < b; }
static inline ap_scalar_t ap_integ_div(ap_integ_t a, ap_scalar_t b) { return ap_fix_acc_div(a, b); }

#else
#error "define exactly one of AP_SCALAR_DOUBLE, AP_SCALAR_FLOAT, AP_SCALAR_FIXED"
#endif

#if !defined(AP_SCALAR_FIXED)
/* double and float alike: the IEEE operators and the deterministic math of ap_math.c */
static inline ap_scalar_t ap_add(ap_scalar_t a, ap_scalar_t b) { return a + b; }
static inline ap_scalar_t ap_sub(ap_scalar_t a, ap_scalar_t b) { return a - b; }
static inline ap_scalar_t ap_mul(ap_scalar_t a, ap_scalar_t b) { return a * b; }
static inline ap_scalar_t ap_div(ap_scalar_t a, ap_scalar_t b) { return a / b; }
static inline ap_scalar_t ap_neg(ap_scalar_t a) { return -a; }
static inline ap_scalar_t ap_sin(ap_scalar_t a) { return ap_math_sin(a); }
static inline ap_scalar_t ap_cos(ap_scalar_t a) { return ap_math_cos(a); }
static inline ap_scalar_t ap_tanh(ap_scalar_t a) { return ap_math_tanh(a); }
static inline ap_scalar_t ap_fmod(ap_scalar_t a, ap_scalar_t m) { return ap_math_fmod(a, m); }
static inline bool ap_is_finite(ap_scalar_t a) { return isfinite(a) != 0; }
static inline bool ap_lt(ap_scalar_t a, ap_scalar_t b) { return a < b; }
#endif

#endif /* AP_SCALAR_H */
