/* Aerodynamic coefficient tables (mirror of rv6dof/aero_database.py). */
#ifndef RV_AERO_DATABASE_H
#define RV_AERO_DATABASE_H

#include "memory.h"
#include "visibility.h"

RV_INTERNAL_BEGIN

enum { AERO_COEFFICIENTS = 6 };  /* C_A, C_N, C_m, C_mq, C_lp, C_l0 */

/* Interpolating view of one database; lengths in m, area in m^2 (docs/aero_database.md). */
typedef struct {
    double area, ref_length, moment_station, knudsen_length, vehicle_length;
    double alpha0_deg, dalpha_deg, log_kn0, dlog_kn;
    size_t n_alpha, n_kn;
    double alpha_top, kn_top;
    unsigned long long content;   /* the file's content hash (rv_content_hash) */
    double *nodes;  /* nodes[((k n_alpha + a) 4 + field) 6 + c], field 0..3 = (f, f_a, f_k, f_ak):
                       the 6 coefficients side by side, so their lookups vectorise */
} AeroTable;

/* Read a converted database (`trajmatch aero convert`, docs/native_fmu.md). 0 on
   success; else -1 and error names the field ("reference.area_m2: missing"). */
int rv_load_aero_database(const char *path, const rv_allocator *memory, AeroTable *table,
                          int *not_found, char *error, size_t size);
void rv_free_aero_database(AeroTable *table, const rv_allocator *memory);

/* (C_A, C_N, C_m, C_mq, C_lp, C_l0) at total angle of attack (rad) and log10 Kn. */
void rv_aero_coefficients(const AeroTable *table, double alpha_rad, double log10_kn, double *restrict out);

/* The first alpha node above zero (rad): where x_cp is taken at alpha = 0. */
double rv_first_alpha_rad(const AeroTable *table);

RV_INTERNAL_END

#endif
