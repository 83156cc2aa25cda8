/* Air data and aerodynamic loads, N components, moments about o (mirror of rv6dof/loads.py). */
#ifndef RV_LOADS_H
#define RV_LOADS_H

#include "model.h"
#include "visibility.h"

RV_INTERNAL_BEGIN

typedef struct {
    double f_x, f_y, f_z, m_x, m_y, m_z;   /* N, N m */
    double speed, qbar, alpha, log10_kn;   /* m/s, Pa, rad, 1 */
    int has_coefficients;                  /* 0 where Python returns None */
    double coefficients[6];                /* the scaled table values used */
} AirDataAndLoads;

void rv_air_data_and_loads(double altitude_m, double u, double v, double w, double p_bar, double q,
                           double r, double thrust, const FlightModel *model, AirDataAndLoads *out);

/* x_cp (m from o, positive toward the nose) = C_m,o d / C_N; NaN where C_N = 0. */
double rv_centre_of_pressure(double c_n, double c_m, const FlightModel *model);

RV_INTERNAL_END

#endif
