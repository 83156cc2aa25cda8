/* Observations (SI): x_cp from o, positive toward the nose; static margin
   (x_cm - x_cp) / L. At alpha = 0 (C_m / C_N = 0/0) x_cp is taken at the first
   alpha node. The model always has a database here (the FMU loads one). */
#include "numerics.h"
#include "observations.h"

#include <math.h>

#include "loads.h"

static double knudsen(double mean_free_path, const FlightModel *model)
{
    double scaled_length = model->aero->knudsen_length * model->density_scale;
    return scaled_length > 0.0 ? mean_free_path / scaled_length : INFINITY;
}

void observe(const double state[STATE_SIZE], const FlightModel *model, double thrust,
             double out[OBSERVATION_SIZE])
{
    double altitude = -state[2];
    AirDataAndLoads loads;
    air_data_and_loads(altitude, state[5], state[6], state[7], state[8], state[9], state[10], thrust,
                       model, &loads);
    double air[4];
    atmosphere_at(model->atmosphere, altitude, air);
    double a = air[2], mean_free_path = air[3];
    const AeroTable *aero = model->aero;
    double coefficients[6];
    const double *used = loads.coefficients;
    double first = first_alpha_rad(aero);
    if (loads.alpha < first * 1e-6) {
        model_coefficients(model, first, loads.log10_kn, coefficients);
        used = coefficients;
    } else if (!loads.has_coefficients) {  /* no loads without air, but x_cp is still the table's */
        model_coefficients(model, loads.alpha, loads.log10_kn, coefficients);
        used = coefficients;
    }
    double x_cp = centre_of_pressure(used[1], used[2], model);
    out[0] = altitude;
    out[1] = loads.speed;
    out[2] = loads.alpha;
    out[3] = loads.speed / a;
    out[4] = loads.qbar;
    out[5] = knudsen(mean_free_path, model);
    out[6] = loads.f_x;
    out[7] = loads.f_y;
    out[8] = loads.f_z;
    out[9] = x_cp;
    out[10] = (model->x_cm - x_cp) / aero->vehicle_length;
}
