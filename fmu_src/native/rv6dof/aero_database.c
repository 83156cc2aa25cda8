/* Aerodynamic coefficient tables on a uniform (alpha_total, log10 Kn) grid,
   interpolated by a C1 bicubic Hermite surface (mirror of rv6dof/aero_database.py).

   The file is the converted form `trajmatch aero convert` writes after the
   Python check `rv6dof.aero_database.problems`; this reader still checks what
   it reads (keys, sizes, finite values, the coefficient limit). */
#include "numerics.h"
#include "aero_database.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "interpolation.h"
#include "table_file.h"
#include "text.h"

#define AERO_FORMAT "trajmatch-aero-native"
#define AERO_VERSION "1"
static const double DEG = 180.0 / RV_PI;
static const double COEFFICIENT_LIMIT = 1.0e4;  /* rv6dof.aero_database.COEFFICIENT_LIMIT */
static const size_t MAX_NODES = 10000000;
static const char *const COEFFICIENT_NAMES[AERO_COEFFICIENTS] = {"C_A", "C_N", "C_m", "C_mq", "C_lp", "C_l0"};

enum { SCALARS = 11 };
static const char *const SCALAR_KEYS[SCALARS] = {
    "geometry.length_m", "reference.area_m2", "reference.length_m", "reference.moment_station_m",
    "reference.knudsen_length_m", "axes.alpha_total_deg.first", "axes.alpha_total_deg.step",
    "axes.alpha_total_deg.count", "axes.log10_knudsen.first", "axes.log10_knudsen.step",
    "axes.log10_knudsen.count"};

/* Reads "key value"; a missing key or a bad value is an error naming the key. */
static int read_scalar(table_file *file, const char *key, double *value, char *error, size_t size)
{
    const char *name = rv_table_file_token(file);
    if (name == NULL || strcmp(name, key) != 0) {
        snprintf(error, size, "%s: missing", key);
        return -1;
    }
    const char *text = rv_table_file_token(file);
    if (text == NULL || !rv_parse_double(text, value)) {
        snprintf(error, size, "%s: '%.40s' must be a finite number", key, text ? text : "");
        return -1;
    }
    return 0;
}

static int check_positive(const char *key, double value, int allow_zero, char *error, size_t size)
{
    if (allow_zero ? value >= 0.0 : value > 0.0) return 0;
    char text[RV_REPR_SIZE];
    snprintf(error, size, "%s: %s must be a number %s 0", key, rv_repr_double(value, text),
             allow_zero ? ">=" : ">");
    return -1;
}

static int check_count(const char *key, double value, size_t *count, char *error, size_t size)
{
    if (value >= 2.0 && value <= 1.0e6 && value == floor(value)) {
        *count = (size_t)value;
        return 0;
    }
    char text[RV_REPR_SIZE];
    snprintf(error, size, "%s: %s must be a whole number >= 2", key, rv_repr_double(value, text));
    return -1;
}

static int read_header(table_file *file, AeroTable *table, char *error, size_t size)
{
    const char *format = rv_table_file_token(file), *version = rv_table_file_token(file);
    if (format == NULL || strcmp(format, AERO_FORMAT) != 0 || version == NULL ||
        strcmp(version, AERO_VERSION) != 0) {
        if (format != NULL && format[0] == '{')
            snprintf(error, size, "a JSON database: the native FMU reads the converted form "
                     "(trajmatch aero convert DB.json -o DB.txt)");
        else
            snprintf(error, size, "format: not a '%s %s' file (trajmatch aero convert writes one)",
                     AERO_FORMAT, AERO_VERSION);
        return -1;
    }
    double v[SCALARS];
    for (int i = 0; i < SCALARS; i++)
        if (read_scalar(file, SCALAR_KEYS[i], &v[i], error, size) != 0) return -1;
    for (int i = 0; i < 5; i++)
        if (check_positive(SCALAR_KEYS[i], v[i], i == 3, error, size) != 0) return -1;
    if (check_positive(SCALAR_KEYS[6], v[6], 0, error, size) != 0 ||
        check_positive(SCALAR_KEYS[9], v[9], 0, error, size) != 0 ||
        check_count(SCALAR_KEYS[7], v[7], &table->n_alpha, error, size) != 0 ||
        check_count(SCALAR_KEYS[10], v[10], &table->n_kn, error, size) != 0)
        return -1;
    if (table->n_alpha * table->n_kn > MAX_NODES) {
        snprintf(error, size, "axes: %zu x %zu nodes is more than %zu", table->n_kn, table->n_alpha,
                 MAX_NODES);
        return -1;
    }
    table->vehicle_length = v[0];
    table->area = v[1];
    table->ref_length = v[2];
    table->moment_station = v[3];
    table->knudsen_length = v[4];
    table->alpha0_deg = v[5];
    table->dalpha_deg = v[6];
    table->log_kn0 = v[8];
    table->dlog_kn = v[9];
    table->alpha_top = (double)(table->n_alpha - 1);
    table->kn_top = (double)(table->n_kn - 1);
    return 0;
}

static int read_grid(table_file *file, const char *name, size_t rows, size_t cols, double *grid,
                     char *error, size_t size)
{
    const char *key = rv_table_file_token(file);
    char expected[32];
    snprintf(expected, sizeof expected, "coefficients.%s", name);
    if (key == NULL || strcmp(key, expected) != 0) {
        snprintf(error, size, "%s: missing", expected);
        return -1;
    }
    for (size_t k = 0; k < rows; k++) {
        for (size_t a = 0; a < cols; a++) {
            const char *text = rv_table_file_token(file);
            double value = 0.0;
            if (text == NULL) {
                snprintf(error, size, "%s[%zu]: has %zu entries, expected %zu", expected, k, a, cols);
                return -1;
            }
            if (!rv_parse_double(text, &value)) {
                snprintf(error, size, "%s[%zu][%zu]: '%.40s' must be a finite number", expected, k, a, text);
                return -1;
            }
            if (fabs(value) > COEFFICIENT_LIMIT) {
                char v[RV_REPR_SIZE], limit[RV_REPR_SIZE];
                snprintf(error, size, "%s[%zu][%zu]: %s must be a number within +-%s", expected, k, a,
                         rv_repr_double(value, v), rv_repr_double(COEFFICIENT_LIMIT, limit));
                return -1;
            }
            grid[k * cols + a] = value;
        }
    }
    return 0;
}

int rv_load_aero_database(const char *path, const rv_allocator *memory, AeroTable *table,
                          int *not_found, char *error, size_t size)
{
    memset(table, 0, sizeof *table);
    table_file file;
    if (rv_table_file_open(&file, path, memory, not_found, error, size) != 0) return -1;
    if (read_header(&file, table, error, size) != 0) { rv_table_file_close(&file); return -1; }
    table->content = file.content;
    size_t rows = table->n_kn, cols = table->n_alpha, count = rows * cols;
    double *grid = memory->allocate(count + rows + cols, sizeof(double));
    double *single = memory->allocate(4 * count, sizeof(double));
    table->nodes = memory->allocate(4 * AERO_COEFFICIENTS * count, sizeof(double));
    int failed = (grid == NULL || single == NULL || table->nodes == NULL);
    if (failed) snprintf(error, size, "out of memory for %zu nodes", count);
    for (int c = 0; !failed && c < AERO_COEFFICIENTS; c++) {
        failed = read_grid(&file, COEFFICIENT_NAMES[c], rows, cols, grid, error, size) != 0;
        if (failed) break;
        rv_hermite_nodes(grid, rows, cols, single, grid + count);
        for (size_t j = 0; j < count; j++)
            for (size_t f = 0; f < 4; f++)
                table->nodes[(4 * j + f) * AERO_COEFFICIENTS + (size_t)c] = single[4 * j + f];
    }
    if (!failed && rv_table_file_token(&file) != NULL) {
        snprintf(error, size, "more values than the %zu x %zu grids of the 6 coefficients", rows, cols);
        failed = 1;
    }
    rv_table_file_close(&file);
    if (grid) memory->release(grid);
    if (single) memory->release(single);
    if (failed) {
        rv_free_aero_database(table, memory);
        return -1;
    }
    return 0;
}

void rv_free_aero_database(AeroTable *table, const rv_allocator *memory)
{
    if (table->nodes != NULL) memory->release(table->nodes);
    memset(table, 0, sizeof *table);
}

void rv_aero_coefficients(const AeroTable *table, double alpha_rad, double log10_kn, double *restrict out)
{
    size_t ia, ik;
    double ta, tk, wa[4], wk[4];
    rv_grid_coordinate((alpha_rad * DEG - table->alpha0_deg) / table->dalpha_deg, table->alpha_top, &ia, &ta);
    rv_grid_coordinate((log10_kn - table->log_kn0) / table->dlog_kn, table->kn_top, &ik, &tk);
    rv_hermite_weights(ta, wa);
    rv_hermite_weights(tk, wk);
    double a0 = wa[0], a1 = wa[1], b0 = wa[2], b1 = wa[3];
    double k0 = wk[0], k1 = wk[1], l0 = wk[2], l1 = wk[3];
    size_t row = table->n_alpha, j = ik * row + ia;
    const double *restrict n00 = table->nodes + 4 * AERO_COEFFICIENTS * j;
    const double *restrict n01 = table->nodes + 4 * AERO_COEFFICIENTS * (j + 1);
    const double *restrict n10 = table->nodes + 4 * AERO_COEFFICIENTS * (j + row);
    const double *restrict n11 = table->nodes + 4 * AERO_COEFFICIENTS * (j + row + 1);
    /* A corner's (f, f_a, f_k, f_ak), the Python's (f.., s.., d.., x..), at F, FA, FK, FAK + c: the
       six coefficients side by side, so the loop vectorises with each one's operations unchanged. */
    enum { F = 0, FA = AERO_COEFFICIENTS, FK = 2 * AERO_COEFFICIENTS, FAK = 3 * AERO_COEFFICIENTS };
    for (int c = 0; c < AERO_COEFFICIENTS; c++) {
        out[c] = k0 * (a0 * n00[F + c] + a1 * n01[F + c] + b0 * n00[FA + c] + b1 * n01[FA + c])
               + k1 * (a0 * n10[F + c] + a1 * n11[F + c] + b0 * n10[FA + c] + b1 * n11[FA + c])
               + l0 * (a0 * n00[FK + c] + a1 * n01[FK + c] + b0 * n00[FAK + c] + b1 * n01[FAK + c])
               + l1 * (a0 * n10[FK + c] + a1 * n11[FK + c] + b0 * n10[FAK + c] + b1 * n11[FAK + c]);
    }
}

double rv_first_alpha_rad(const AeroTable *table)
{
    return (table->alpha0_deg + table->dalpha_deg) / DEG;
}
