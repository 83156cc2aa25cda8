/* US Standard Atmosphere 1976 from the shipped table (mirror of rv6dof/atmosphere.py). */
#ifndef RV_ATMOSPHERE_H
#define RV_ATMOSPHERE_H

#include "memory.h"
#include "visibility.h"

RV_INTERNAL_BEGIN

typedef struct {
    size_t rows;
    double h0, dh, top;   /* first altitude (m), spacing (m), intervals (float) */
    unsigned long long content;   /* the file's content hash (rv_content_hash) */
    double *at_coef;      /* per interval: cubics of ln rho, T, a, ln lambda (16) */
    double *eom_coef;     /* per interval: cubics of ln rho and log10 lambda (8) */
} AtmosphereTable;

/* Read a table file written by the build (orchestrator/io/native_tables.py; docs/native_fmu.md, "Resources").
   0 on success; else -1, error says why (not_found: the file does not exist). */
int rv_load_atmosphere_table(const char *path, const rv_allocator *memory, AtmosphereTable *table,
                             int *not_found, char *error, size_t size);
void rv_free_atmosphere_table(AtmosphereTable *table, const rv_allocator *memory);

/* (rho kg/m^3, T K, a m/s, lambda m) at geometric altitude (m), clamped to the table. */
void rv_atmosphere_at(const AtmosphereTable *table, double altitude_m, double out[4]);

/* (rho kg/m^3, log10 lambda in m): the lookup of the equations of motion. */
void rv_density_and_log10_mean_free_path(const AtmosphereTable *table, double altitude_m,
                                         double *rho, double *log10_mean_free_path);

RV_INTERNAL_END

#endif
