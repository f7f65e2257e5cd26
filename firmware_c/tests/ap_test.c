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
