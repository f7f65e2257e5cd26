/* ap_test.c - test support: checks, vector files, error statistics. */
#include "ap_test.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int failures = 0;
static int checks = 0;

void ap_check(bool ok, const char *file, int line, const char *what)
{
    checks++;
    if (!ok) {
        failures++;
        fprintf(stderr, "%s:%d: FAILED: %s\n", file, line, what);
    }
}

void ap_check_close(double got, double want, double tol, const char *file, int line,
                    const char *what)
{
    const bool ok = fabs(got - want) <= tol;
    checks++;
    if (!ok) {
        failures++;
        fprintf(stderr, "%s:%d: FAILED: %s: got %.17g, want %.17g (|diff| %.3g > %.3g)\n", file,
                line, what, got, want, fabs(got - want), tol);
    }
}

int ap_test_done(const char *name)
{
    printf("%s [%s]: %d checks, %d failed\n", name, ap_host_scalar_name(), checks, failures);
    return (failures == 0) ? 0 : 1;
}

static void die(const char *what, const char *detail)
{
    fprintf(stderr, "vectors: %s: %s\n", what, detail);
    exit(2);
}

void ap_vectors_load(ap_vectors_t *v, const char *dir, const char *name)
{
    char path[1024];
    char line[256];
    char data_name[128] = "";
    memset(v, 0, sizeof(*v));
    snprintf(path, sizeof(path), "%s/%s.txt", dir, name);
    FILE *f = fopen(path, "r");
    if (f == NULL) {
        die("cannot open", path);
    }
    while (fgets(line, (int)sizeof(line), f) != NULL) {
        char key[32];
        char val[128];
        int code = 0;
        line[strcspn(line, "\n")] = '\0';
        if (sscanf(line, "%31s %127s", key, val) != 2 || key[0] == '#') {
            continue;
        }
        if (strcmp(key, "format") == 0 && strcmp(line, "format ap-vectors 2") != 0) {
            die("unknown format", line);
        } else if (strcmp(key, "rows") == 0) {
            v->rows = (size_t)strtoul(val, NULL, 10);
        } else if (strcmp(key, "data") == 0) {
            snprintf(data_name, sizeof(data_name), "%s", val);
        } else if (strcmp(key, "col") == 0) {
            if (v->cols >= AP_VEC_MAX_COLS) {
                die("too many columns", path);
            }
            if (strlen(val) >= sizeof(v->names[0])) {
                die("column name too long", val);
            }
            memcpy(v->names[v->cols], val, strlen(val) + 1U);
            v->cols++;
        } else if (sscanf(line, "%31s %127s %d", key, val, &code) == 3) {
            if (strcmp(key, "surge") == 0) {
                v->choice_surge = code;
            } else if (strcmp(key, "depth") == 0) {
                v->choice_depth = code;
            } else if (strcmp(key, "heading") == 0) {
                v->choice_heading = code;
            }
        }
    }
    fclose(f);
    if (v->rows == 0U || v->cols == 0U || data_name[0] == '\0') {
        die("incomplete header", path);
    }
    const uint32_t probe = 1U;
    if (*(const uint8_t *)&probe != 1U) {
        die("big-endian host", "the vectors are little-endian float64");
    }
    snprintf(path, sizeof(path), "%s/%s", dir, data_name);
    f = fopen(path, "rb");
    if (f == NULL) {
        die("cannot open", path);
    }
    v->data = malloc(v->rows * v->cols * sizeof(double));
    if (v->data == NULL) {
        die("out of memory", path);
    }
    if (fread(v->data, sizeof(double), v->rows * v->cols, f) != v->rows * v->cols) {
        die("short data file", path);
    }
    fclose(f);
}

void ap_vectors_free(ap_vectors_t *v)
{
    free(v->data);
    v->data = NULL;
}

size_t ap_vectors_col(const ap_vectors_t *v, const char *name)
{
    for (size_t i = 0U; i < v->cols; ++i) {
        if (strcmp(v->names[i], name) == 0) {
            return i;
        }
    }
    die("no such column", name);
    return 0U;
}

double ap_vectors_at(const ap_vectors_t *v, size_t row, size_t col)
{
    return v->data[(row * v->cols) + col];
}

int32_t ap_vectors_flag(const ap_vectors_t *v, size_t row, const char *field)
{
    const int32_t f = (int32_t)ap_vectors_at(v, row, ap_vectors_col(v, "flags"));
    int32_t r = -1;
    if (strcmp(field, "segment") == 0) {
        r = f % 16;
    } else if (strcmp(field, "depth_mode") == 0) {
        r = (f / 16) % 4;
    } else if (strcmp(field, "sat_surge") == 0) {
        r = (f / 64) % 2;
    } else if (strcmp(field, "sat_roll") == 0) {
        r = (f / 128) % 2;
    } else if (strcmp(field, "sat_depth") == 0) {
        r = (f / 256) % 2;
    } else if (strcmp(field, "sat_heading") == 0) {
        r = (f / 512) % 2;
    } else if (strcmp(field, "lim_x_prop_up") == 0) {
        r = (f / 1024) % 2;
    } else if (strcmp(field, "lim_x_prop_down") == 0) {
        r = (f / 2048) % 2;
    } else if (strcmp(field, "lim_delta_s_up") == 0) {
        r = (f / 4096) % 2;
    } else if (strcmp(field, "lim_delta_s_down") == 0) {
        r = (f / 8192) % 2;
    } else {
        die("no such flag", field);
    }
    return r;
}

void ap_params_for(const ap_vectors_t *v, ap_params_t *p)
{
    *p = ap_defaults_table_7_2;
    p->surge = v->choice_surge;
    p->depth = v->choice_depth;
    p->heading = v->choice_heading;
}

double ap_vectors_get(const ap_vectors_t *v, size_t row, const char *name)
{
    return ap_vectors_at(v, row, ap_vectors_col(v, name));
}

void ap_replay_heading(const char *dir, const char *set, bool sims)
{
    const char *law = sims ? "heading_sims" : "heading_cascaded";
    char names[2][64];
    ap_vectors_t v;
    ap_params_t p;
    ap_heading_sims_state_t st_sims;
    ap_heading_cascaded_state_t st_cascaded;
    ap_err_t e[2];
    ap_vectors_load(&v, dir, set);
    ap_params_for(&v, &p);
    ap_heading_sims_init(&p.heading_sims, &st_sims);
    ap_heading_cascaded_init(&p.heading_cascaded, &st_cascaded);
    (void)snprintf(names[0], sizeof names[0], "%s delta_r (rad)", law);
    (void)snprintf(names[1], sizeof names[1], "%s sigma", law);
    ap_err_init(&e[0], names[0], AP_TOL(DELTA_R));
    ap_err_init(&e[1], names[1], AP_TOL(SIGMA));
    for (size_t k = 0U; k < v.rows; ++k) {
        const ap_heading_input_t in = {
            ap_s(ap_vectors_get(&v, k, "psi")), ap_s(ap_vectors_get(&v, k, "psi_ref")),
            ap_s(0.0), ap_s(ap_vectors_get(&v, k, "v")), ap_s(ap_vectors_get(&v, k, "r"))};
        ap_heading_output_t out;
        if (sims) {
            ap_heading_sims_step(&p.heading_sims, &st_sims, &in, &out, p.dt);
        } else {
            ap_heading_cascaded_step(&p.heading_cascaded, &st_cascaded, &in, &out, p.dt);
        }
        ap_err_add(&e[0], k, ap_d(out.delta_r), ap_vectors_get(&v, k, "delta_r"));
        ap_err_add(&e[1], k, ap_d(out.sigma), ap_vectors_get(&v, k, "sigma"));
    }
    ap_err_check(&e[0]);
    ap_err_check(&e[1]);
    ap_vectors_free(&v);
}

void ap_replay_depth(const char *dir, const char *set, bool switched)
{
    const char *law = switched ? "depth_switched" : "depth_cascaded";
    char names[2][64];
    ap_vectors_t v;
    ap_params_t p;
    ap_depth_switched_state_t st_switched;
    ap_depth_cascaded_state_t st_cascaded;
    ap_err_t e[2];
    size_t modes = 0U;
    ap_vectors_load(&v, dir, set);
    ap_params_for(&v, &p);
    ap_depth_switched_init(&p.depth_switched, &st_switched);
    ap_depth_cascaded_init(&p.depth_cascaded, &st_cascaded);
    (void)snprintf(names[0], sizeof names[0], "%s delta_s (rad)", law);
    (void)snprintf(names[1], sizeof names[1], "%s theta_d (rad)", law);
    ap_err_init(&e[0], names[0], AP_TOL(DELTA_S));
    ap_err_init(&e[1], names[1], AP_TOL(THETA_D));
    for (size_t k = 0U; k < v.rows; ++k) {
        /* the switched law has no integrator: the limits would change nothing */
        const ap_depth_input_t in = {
            ap_s(ap_vectors_get(&v, k, "z")), ap_s(ap_vectors_get(&v, k, "depth_ref")),
            ap_s(ap_vectors_get(&v, k, "theta")), ap_s(ap_vectors_get(&v, k, "q")),
            ap_s(ap_vectors_get(&v, k, "w")), ap_s(ap_vectors_get(&v, k, "u")),
            (!switched) && (ap_vectors_flag(&v, k, "lim_delta_s_up") != 0),
            (!switched) && (ap_vectors_flag(&v, k, "lim_delta_s_down") != 0)};
        ap_depth_output_t out;
        if (switched) {
            ap_depth_switched_step(&p.depth_switched, &st_switched, &in, &out, p.dt);
            if (out.mode != ap_vectors_flag(&v, k, "depth_mode")) {
                modes++;
            }
        } else {
            ap_depth_cascaded_step(&p.depth_cascaded, &st_cascaded, &in, &out, p.dt);
        }
        ap_err_add(&e[0], k, ap_d(out.delta_s), ap_vectors_get(&v, k, "delta_s"));
        ap_err_add(&e[1], k, ap_d(out.theta_d), ap_vectors_get(&v, k, "theta_d"));
    }
    ap_err_check(&e[0]);
    ap_err_check(&e[1]);
    if (switched) {
        CHECK(modes == 0U && st_switched.switch_count >= 4U);
    }
    ap_vectors_free(&v);
}

size_t ap_sat_differs(bool saturated, const ap_vectors_t *v, size_t row, const char *field,
                      bool at_limit)
{
    const bool differs = (saturated ? 1 : 0) != ap_vectors_flag(v, row, field);
    return (differs && ((ap_lsb() == 0.0) || !at_limit)) ? 1U : 0U;
}

void ap_replay_done(const ap_err_t *e, size_t flags, ap_vectors_t *v)
{
    ap_err_check(e);
    CHECK(flags == 0U);
    ap_vectors_free(v);
}

void ap_err_init(ap_err_t *e, const char *name, double tol)
{
    e->name = name;
    e->tol = tol;
    e->max_err = 0.0;
    e->worst_row = 0U;
    e->n = 0U;
}

void ap_err_add(ap_err_t *e, size_t row, double got, double want)
{
    const double err = fabs(got - want);
    if (!(err <= e->max_err)) { /* also catches NaN */
        e->max_err = err;
        e->worst_row = row;
    }
    e->n++;
}

void ap_err_check(const ap_err_t *e)
{
    printf("  %-28s max |c - py| %.3e at row %zu (tolerance %.3e, %zu values)\n", e->name,
           e->max_err, e->worst_row, e->tol, e->n);
    ap_check(e->max_err <= e->tol, __FILE__, __LINE__, e->name);
}

const char *ap_test_vectors_dir(int argc, char **argv)
{
    return (argc > 1) ? argv[1] : "tests/vectors";
}

ap_scalar_t ap_s(double x)
{
    return ap_host_from_double(x);
}

double ap_d(ap_scalar_t x)
{
    return ap_host_to_double(x);
}

double ap_lsb(void)
{
#if defined(AP_SCALAR_FIXED)
    return 1.0 / 65536.0;
#elif defined(AP_SCALAR_FLOAT)
    return 1.1920928955078125e-07;
#else
    return 0.0;
#endif
}
