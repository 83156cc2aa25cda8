/* US Standard Atmosphere 1976, 0 to 1000 km, interpolated from a shipped table.

   Mirror of rv6dof/atmosphere.py: density and mean free path interpolated in
   their logarithm, temperature and speed of sound directly, all by PCHIP
   cubics; log10 lambda is the ln lambda cubic times log10 e. */
#include "numerics.h"
#include "atmosphere.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "interpolation.h"
#include "table_file.h"
#include "text.h"

#define ATMOSPHERE_FORMAT "trajmatch-atmosphere"
#define ATMOSPHERE_VERSION "1"
enum { COLUMNS = 5 };  /* altitude_m density_kg_m3 temperature_K speed_of_sound_m_s mean_free_path_m */
static const char *const COLUMN_NAMES[COLUMNS] = {
    "altitude_m", "density_kg_m3", "temperature_K", "speed_of_sound_m_s", "mean_free_path_m"};
static const double SPACING_RTOL = 1e-6;  /* allowed deviation of an altitude from h0 + i dh, in dh */

static int read_header(table_file *file, size_t *rows, char *error, size_t size)
{
    const char *format = rv_table_file_token(file), *version = rv_table_file_token(file);
    if (format == NULL || version == NULL || strcmp(format, ATMOSPHERE_FORMAT) != 0 ||
        strcmp(version, ATMOSPHERE_VERSION) != 0) {
        snprintf(error, size, "not a '%s %s' table", ATMOSPHERE_FORMAT, ATMOSPHERE_VERSION);
        return -1;
    }
    const char *key = rv_table_file_token(file), *count = rv_table_file_token(file);
    double value = 0.0;
    if (key == NULL || strcmp(key, "rows") != 0 || count == NULL || !rv_parse_double(count, &value) ||
        value < 2.0 || value > 1.0e7 || value != floor(value)) {
        snprintf(error, size, "header: 'rows N' with N >= 2 expected");
        return -1;
    }
    for (int c = 0; c < COLUMNS; c++) {
        const char *name = rv_table_file_token(file);
        if (name == NULL || strcmp(name, COLUMN_NAMES[c]) != 0) {
            snprintf(error, size, "header: column %d must be '%s'", c + 1, COLUMN_NAMES[c]);
            return -1;
        }
    }
    *rows = (size_t)value;
    return 0;
}

static int read_columns(table_file *file, size_t rows, double *columns, char *error, size_t size)
{
    for (size_t i = 0; i < rows; i++) {
        for (int c = 0; c < COLUMNS; c++) {
            const char *token = rv_table_file_token(file);
            double value = 0.0;
            if (token == NULL) {
                snprintf(error, size, "row %zu, column '%s': missing (expected %zu rows)", i,
                         COLUMN_NAMES[c], rows);
                return -1;
            }
            if (!rv_parse_double(token, &value) || (c > 0 && !(value > 0.0))) {
                snprintf(error, size, "row %zu, column '%s': '%.40s' is not a finite number%s", i,
                         COLUMN_NAMES[c], token, c > 0 ? " > 0" : "");
                return -1;
            }
            columns[(size_t)c * rows + i] = value;
        }
    }
    if (rv_table_file_token(file) != NULL) {
        snprintf(error, size, "more values than %zu rows", rows);
        return -1;
    }
    const double *h = columns;
    size_t n = rows - 1;
    double dh = (h[n] - h[0]) / (double)n;
    char a[RV_REPR_SIZE], b[RV_REPR_SIZE];
    for (size_t i = 1; i <= n; i++) {
        if (!(h[i] > h[i - 1])) {
            snprintf(error, size, "row %zu, column 'altitude_m': altitude %s m does not increase from %s m",
                     i, rv_repr_double(h[i], a), rv_repr_double(h[i - 1], b));
            return -1;
        }
    }
    for (size_t i = 1; i <= n; i++) {
        double expected = h[0] + (double)i * dh;
        if (fabs(h[i] - expected) > SPACING_RTOL * dh) {
            snprintf(error, size, "row %zu, column 'altitude_m': altitude %s m breaks uniform spacing",
                     i, rv_repr_double(h[i], a));
            return -1;
        }
    }
    return 0;
}

int rv_load_atmosphere_table(const char *path, const rv_allocator *memory, AtmosphereTable *table,
                             int *not_found, char *error, size_t size)
{
    memset(table, 0, sizeof *table);
    table_file file;
    if (rv_table_file_open(&file, path, memory, not_found, error, size) != 0) return -1;
    size_t rows = 0;
    if (read_header(&file, &rows, error, size) != 0) { rv_table_file_close(&file); return -1; }
    size_t n = rows - 1;
    /* columns (5 rows), logs (2 rows), slopes (rows), segments (4 n) */
    double *work = memory->allocate(COLUMNS * rows + 3 * rows + 4 * n, sizeof(double));
    double *coefficients = memory->allocate(24 * n, sizeof(double));
    if (work == NULL || coefficients == NULL) {
        if (work) memory->release(work);
        if (coefficients) memory->release(coefficients);
        rv_table_file_close(&file);
        snprintf(error, size, "out of memory for %zu rows", rows);
        return -1;
    }
    int failed = read_columns(&file, rows, work, error, size);
    rv_table_file_close(&file);
    if (failed) {
        memory->release(work);
        memory->release(coefficients);
        return -1;
    }
    const double *h = work, *density = work + rows, *temperature = work + 2 * rows;
    const double *sound = work + 3 * rows, *mean_free_path = work + 4 * rows;
    double *log_rho = work + 5 * rows, *log_mfp = work + 6 * rows, *slopes = work + 7 * rows;
    double *segments = work + 8 * rows;
    for (size_t i = 0; i < rows; i++) {
        log_rho[i] = log(density[i]);
        log_mfp[i] = log(mean_free_path[i]);
    }
    volatile double ten = 10.0;    /* libm at run time, as Python computes it */
    const double log10_e = 1.0 / log(ten);
    table->rows = rows;
    table->content = file.content;
    table->h0 = h[0];
    table->dh = (h[n] - h[0]) / (double)n;
    table->top = (double)n;
    table->at_coef = coefficients;
    table->eom_coef = coefficients + 16 * n;
    const double *sources[4] = {log_rho, temperature, sound, log_mfp};
    for (int s = 0; s < 4; s++) {
        rv_cubic_segments(sources[s], rows, slopes, segments);
        for (size_t i = 0; i < n; i++) {
            for (int j = 0; j < 4; j++) {
                double c = segments[4 * i + (size_t)j];
                table->at_coef[16 * i + 4 * (size_t)s + (size_t)j] = c;
                if (s == 0) table->eom_coef[8 * i + (size_t)j] = c;
                if (s == 3) table->eom_coef[8 * i + 4 + (size_t)j] = c * log10_e;
            }
        }
    }
    memory->release(work);
    return 0;
}

void rv_free_atmosphere_table(AtmosphereTable *table, const rv_allocator *memory)
{
    if (table->at_coef != NULL) memory->release(table->at_coef);
    memset(table, 0, sizeof *table);
}

void rv_atmosphere_at(const AtmosphereTable *table, double altitude_m, double out[4])
{
    size_t i;
    double f;
    rv_grid_coordinate((altitude_m - table->h0) / table->dh, table->top, &i, &f);
    const double *c = table->at_coef + 16 * i;
    out[0] = exp(c[0] + f * (c[1] + f * (c[2] + f * c[3])));
    out[1] = c[4] + f * (c[5] + f * (c[6] + f * c[7]));
    out[2] = c[8] + f * (c[9] + f * (c[10] + f * c[11]));
    out[3] = exp(c[12] + f * (c[13] + f * (c[14] + f * c[15])));
}

void rv_density_and_log10_mean_free_path(const AtmosphereTable *table, double altitude_m,
                                         double *rho, double *log10_mean_free_path)
{
    size_t i;
    double f;
    rv_grid_coordinate((altitude_m - table->h0) / table->dh, table->top, &i, &f);
    const double *c = table->eom_coef + 8 * i;
    *rho = exp(c[0] + f * (c[1] + f * (c[2] + f * c[3])));
    *log10_mean_free_path = c[4] + f * (c[5] + f * (c[6] + f * c[7]));
}
