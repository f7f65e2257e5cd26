/*
 * ap_test.h - what the C unit tests share: checks, the golden vectors of tests/vectors/
 * (format in firmware_c/tools/gen_vectors.py), and error statistics against the tolerances
 * of ap_tolerances.h. Test code: it may use the heap and stdio; the library never does.
 */
#ifndef AP_TEST_H
#define AP_TEST_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "ap_defaults_table_7_2.h"
#include "ap_host.h"
#include "ap_tolerances.h"

#define AP_VEC_MAX_COLS 32U
#define AP_TEST_PI 3.141592653589793

typedef struct {
    size_t rows;
    size_t cols;
    char names[AP_VEC_MAX_COLS][24];
    int32_t choice_surge;
    int32_t choice_depth;
    int32_t choice_heading;
    double *data;
} ap_vectors_t;

/* checks: every failure is printed; ap_test_done returns the exit code */
void ap_check(bool ok, const char *file, int line, const char *what);
void ap_check_close(double got, double want, double tol, const char *file, int line,
                    const char *what);
int ap_test_done(const char *name);
#define CHECK(c) ap_check((c), __FILE__, __LINE__, #c)
#define CHECK_CLOSE(got, want, tol) \
    ap_check_close((got), (want), (tol), __FILE__, __LINE__, #got " ~ " #want)

/* golden vectors: dir/name.txt + the data file it names; exits on any error */
void ap_vectors_load(ap_vectors_t *v, const char *dir, const char *name);
void ap_vectors_free(ap_vectors_t *v);
size_t ap_vectors_col(const ap_vectors_t *v, const char *name);
double ap_vectors_at(const ap_vectors_t *v, size_t row, size_t col);
/* fields packed in the flags column: "segment", "depth_mode", "sat_surge", "sat_roll",
 * "sat_depth", "sat_heading", "lim_x_prop_up", "lim_x_prop_down", "lim_delta_s_up",
 * "lim_delta_s_down" */
int32_t ap_vectors_flag(const ap_vectors_t *v, size_t row, const char *field);
/* the generated Table 7.2 params with the vector set's controller choices */
void ap_params_for(const ap_vectors_t *v, ap_params_t *p);

/* max |got - want| over a series */
typedef struct {
    const char *name;
    double tol;
    double max_err;
    size_t worst_row;
    size_t n;
} ap_err_t;

void ap_err_init(ap_err_t *e, const char *name, double tol);
void ap_err_add(ap_err_t *e, size_t row, double got, double want);
void ap_err_check(const ap_err_t *e); /* CHECK(max_err <= tol) and print the figure */

/* the column name at row */
double ap_vectors_get(const ap_vectors_t *v, size_t row, const char *name);

/* A heading law's replay of vector set `set` (sims, else cascaded): delta_r and sigma within
 * AP_TOL. A depth law's (switched, else cascaded): delta_s and theta_d within AP_TOL, the
 * cascaded law fed the vectors' measured-actuator limits; the switched law's mode on every
 * row and at least 4 switches. Each prints its figures and CHECKs. */
void ap_replay_heading(const char *dir, const char *set, bool sims);
void ap_replay_depth(const char *dir, const char *set, bool switched);

/* 1 where a unit's saturated flag differs from the vectors' `field` at row unexplained, else 0:
 * a build that rounds (ap_lsb() > 0) may differ where the output is within its tolerance of a
 * limit (at_limit) */
size_t ap_sat_differs(bool saturated, const ap_vectors_t *v, size_t row, const char *field,
                      bool at_limit);
/* the end of a replay: ap_err_check(e), CHECK(flags == 0) and free v */
void ap_replay_done(const ap_err_t *e, size_t flags, ap_vectors_t *v);

/* the vectors directory: argv[1] or the build's default */
const char *ap_test_vectors_dir(int argc, char **argv);

/* scalar helpers for hand-written cases */
ap_scalar_t ap_s(double x);
double ap_d(ap_scalar_t x);
/* one LSB of the build's scalar at magnitude x (double: 0 for exact comparisons) */
double ap_lsb(void);

#endif /* AP_TEST_H */
