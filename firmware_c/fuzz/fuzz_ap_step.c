/* fuzz_ap_step.c - libFuzzer harness: ap_step (firmware_c/src/ap_autopilot.c, double build)
 * on arbitrary sensor inputs. The input is a sequence of ticks, each 17 doubles (t_s, the 12
 * states, 4 measured actuators; any bit pattern: NaN, inf, denormals) and one byte (bit 0:
 * has_measured), flown by one autopilot on the Table 7.2 defaults. Properties: no non-finite
 * output escapes, every output within its actuator limit, mode and cause from their tables. */
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ap_autopilot.h"
#include "ap_defaults_table_7_2.h"

#define TICK_BYTES (17U * sizeof(double) + 1U)

static void check(const char *what, double v, double lo, double hi)
{
    if (!isfinite(v) || (v < lo) || (v > hi)) {
        fprintf(stderr, "fuzz_ap_step: %s = %.17g outside [%g, %g]\n", what, v, lo, hi);
        abort();
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static ap_state_t state;
    const ap_params_t *p = &ap_defaults_table_7_2;
    ap_init(p, &state);
    const double fin = p->depth_switched.delta_max + 1e-12;
    for (size_t off = 0U; off + TICK_BYTES <= size; off += TICK_BYTES) {
        double v[17];
        memcpy(v, data + off, sizeof v);
        ap_input_t in;
        in.t_s = v[0];
        memcpy(in.state, &v[1], sizeof in.state);
        memcpy(in.measured, &v[13], sizeof in.measured);
        in.has_measured = (data[off + TICK_BYTES - 1U] & 1U) != 0U;
        ap_output_t out;
        ap_step(p, &state, &in, &out);
        check("x_prop_n", out.x_prop_n, p->surge_fl.x_prop_min_n, p->surge_fl.x_prop_max_n);
        check("delta_s", out.delta_s, -fin, fin);
        check("delta_r", out.delta_r, -fin, fin);
        check("k_prop_nm", out.k_prop_nm, -1e6, 1e6);
        check("fins.upper_rudder_rad", out.fins.upper_rudder_rad, -2.0 * fin, 2.0 * fin);
        check("fins.lower_rudder_rad", out.fins.lower_rudder_rad, -2.0 * fin, 2.0 * fin);
        check("fins.port_stern_rad", out.fins.port_stern_rad, -2.0 * fin, 2.0 * fin);
        check("fins.stbd_stern_rad", out.fins.stbd_stern_rad, -2.0 * fin, 2.0 * fin);
        if ((state.mode < AP_MODE_INIT) || (state.mode > AP_MODE_STOPPED) ||
            (state.failsafe_cause < AP_FAILSAFE_NONE) ||
            (state.failsafe_cause > AP_FAILSAFE_SENSOR_IMPLAUSIBLE)) {
            fprintf(stderr, "fuzz_ap_step: mode %d cause %d\n", (int)state.mode,
                    (int)state.failsafe_cause);
            abort();
        }
    }
    return 0;
}
