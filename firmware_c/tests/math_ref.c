/* math_ref.c - test code: src/ap_math.c built a second time for test_math_float, with the
 * other two_prod_err (AP_MATH_FMA 1: one fmaf, where the host library has Dekker's product)
 * and fdlibm's tanh limit 22 (the library's float build stops at 9.25), its functions renamed
 * ap_ref_*; test_math.c compares the two builds bit for bit. */
#define AP_MATH_FMA 1
#define AP_MATH_TANH_ONE 22.0F
#define ap_math_sin ap_ref_sin
#define ap_math_cos ap_ref_cos
#define ap_math_tanh ap_ref_tanh
#define ap_math_fmod ap_ref_fmod
#include "ap_math.c"
