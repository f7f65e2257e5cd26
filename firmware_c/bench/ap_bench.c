/* ap_bench.c - step the recorded mission through ap_step, for instruction counts.
 *
 *   ap_bench_<variant> <vectors dir> <vector set> <ticks>
 *
 * Loads and converts every recorded input first, then runs ap_step <ticks> times over them
 * (cycling). hil/bench.py runs it under callgrind with <ticks> = N and 0 and reports
 * (total - baseline) / N instructions per tick. Prints a checksum of the outputs. */
#include <stdio.h>
#include <stdlib.h>

#include "ap_test.h"

int main(int argc, char **argv)
{
    if (argc != 4) {
        fprintf(stderr, "usage: %s <vectors dir> <vector set> <ticks>\n", argv[0]);
        return 2;
    }
    static const char *const names[AP_N_STATES] = {"x", "y", "z", "phi", "theta", "psi",
                                                   "u", "v", "w", "p", "q", "r"};
    ap_vectors_t v;
    ap_params_t p;
    ap_state_t st;
    ap_output_t out;
    const long ticks = strtol(argv[3], NULL, 10);
    ap_vectors_load(&v, argv[1], argv[2]);
    ap_params_for(&v, &p);
    ap_input_t *in = malloc(v.rows * sizeof(ap_input_t));
    if (in == NULL) {
        return 2;
    }
    size_t cols[AP_N_STATES];
    for (uint32_t i = 0U; i < AP_N_STATES; ++i) {
        cols[i] = ap_vectors_col(&v, names[i]);
    }
    const size_t c_t = ap_vectors_col(&v, "t_s");
    const size_t c_fb = ap_vectors_col(&v, "fb_x_prop"); /* then k_prop, delta_s, delta_r */
    for (size_t k = 0U; k < v.rows; ++k) {
        in[k].t_s = ap_s(ap_vectors_at(&v, k, c_t));
        for (uint32_t i = 0U; i < AP_N_STATES; ++i) {
            in[k].state[i] = ap_s(ap_vectors_at(&v, k, cols[i]));
        }
        in[k].has_measured = true; /* the recorded actuator feedback */
        for (uint32_t i = 0U; i < AP_N_GAMMA; ++i) {
            in[k].measured[i] = ap_s(ap_vectors_at(&v, k, c_fb + i));
        }
    }
    ap_init(&p, &st);
    double sum = 0.0;
    size_t k = 0U;
    for (long n = 0; n < ticks; ++n) {
        ap_step(&p, &st, &in[k], &out);
        sum += ap_d(out.x_prop_n) + ap_d(out.delta_s);
        k = (k + 1U == v.rows) ? 0U : k + 1U;
    }
    printf("%s %ld ticks checksum %.17g\n", ap_host_scalar_name(), ticks, sum);
    free(in);
    ap_vectors_free(&v);
    return 0;
}
