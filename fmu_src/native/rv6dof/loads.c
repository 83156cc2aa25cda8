/* Air data and aerodynamic loads (mirror of rv6dof/loads.py; the project's
   reference equations, "Aerodynamic loads (no wind)"):
     V = |(u, v, w)|, qbar = rho V^2 / 2, alpha_t = atan2(sqrt(v^2 + w^2), u)
     F_Ax = -qbar A C_A + T, F_N = qbar A C_N, F_Ay = -F_N v / sqrt(v^2 + w^2), ...
   One atmosphere lookup and one table lookup per call. */
#include "numerics.h"
#include "loads.h"

#include <math.h>

void rv_air_data_and_loads(double altitude_m, double u, double v, double w, double p_bar, double q,
                           double r, double thrust, const FlightModel *model, AirDataAndLoads *out)
{
    double rho, log10_mean_free_path;
    rv_density_and_log10_mean_free_path(model->atmosphere, altitude_m, &rho, &log10_mean_free_path);
    rho *= model->density_scale;
    double crossflow_sq = v * v + w * w;
    double crossflow = sqrt(crossflow_sq);
    double speed_sq = u * u + crossflow_sq;
    double speed = sqrt(speed_sq);
    double qbar = 0.5 * rho * speed_sq;
    double alpha = atan2(crossflow, u);
    double log10_kn = log10_mean_free_path - model->log10_kn_length;
    out->speed = speed;
    out->qbar = qbar;
    out->alpha = alpha;
    out->log10_kn = log10_kn;
    if (!model->has_aero || qbar <= 0.0) {
        out->f_x = thrust;
        out->f_y = out->f_z = out->m_x = out->m_y = out->m_z = 0.0;
        out->has_coefficients = 0;
        return;
    }
    double *c = out->coefficients;
    rv_model_coefficients(model, alpha, log10_kn, c);
    out->has_coefficients = 1;
    double c_a = c[0], c_n = c[1], c_m = c[2], c_mq = c[3], c_lp = c[4], c_l0 = c[5];
    double qa = qbar * model->area;
    double d = model->ref_length;
    double qad = qa * d;
    double damping = qad * d / (2.0 * speed);
    double m_x = damping * c_lp * p_bar + qad * c_l0;
    double m_y = damping * c_mq * q;
    double m_z = damping * c_mq * r;
    out->f_x = thrust - qa * c_a;
    out->m_x = m_x;
    if (crossflow > 0.0) {
        double moment = qad * (c_m + c_n * model->moment_shift) / crossflow;
        double normal = qa * c_n / crossflow;
        out->f_y = -normal * v;
        out->f_z = -normal * w;
        out->m_y = m_y + moment * w;
        out->m_z = m_z - moment * v;
        return;
    }
    out->f_y = 0.0;
    out->f_z = 0.0;
    out->m_y = m_y;
    out->m_z = m_z;
}

double rv_centre_of_pressure(double c_n, double c_m, const FlightModel *model)
{
    if (c_n == 0.0) return NAN;
    return (c_m / c_n + model->moment_shift) * model->ref_length;
}
