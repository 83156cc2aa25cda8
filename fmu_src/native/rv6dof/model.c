/* The flight model (mirror of rv6dof/model.py): derived constants as plain doubles. */
#include "numerics.h"
#include "model.h"

#include <math.h>
#include <string.h>

double rv_transverse_inertia_about_cm(double m, double x_cm, double I)
{
    return I - m * x_cm * x_cm;
}

double rv_theta_limit_rad(void)
{
    volatile double limit_deg = 89.5;   /* not folded at compile time: Python computes it at run time */
    return limit_deg * (RV_PI / 180.0);
}

void rv_flight_model(FlightModel *model, double m, double x_cm, double Ixx, double I, double g0,
                     int inverse_square_gravity, double density_scale, const RoundEarth *earth,
                     const double site[2], double reference_station, const double aero_scales[3],
                     const AtmosphereTable *atmosphere, const AeroTable *aero, const Propellant *propellant)
{
    model->m = m;
    model->x_cm = x_cm;
    model->Ixx = Ixx;
    model->I_cm = rv_transverse_inertia_about_cm(m, x_cm, I);
    model->I = I;
    model->g0 = g0;
    model->inverse_square_gravity = inverse_square_gravity;
    model->density_scale = density_scale;
    model->has_earth = earth != NULL;
    if (earth != NULL) model->earth = *earth;
    else memset(&model->earth, 0, sizeof model->earth);
    model->site[0] = site[0];
    model->site[1] = site[1];
    model->atmosphere = atmosphere;
    model->aero = aero;
    model->cos_theta_limit = cos(rv_theta_limit_rad());
    model->has_aero = aero != NULL && density_scale > 0.0;
    model->area = aero ? aero->area : 0.0;
    model->ref_length = aero ? aero->ref_length : 1.0;
    /* C_m,o = C_m,db + C_N (s_o - s_db) / d (docs/equations.md, "Aerodynamic loads") */
    model->moment_shift = aero ? (reference_station - aero->moment_station) / aero->ref_length : 0.0;
    /* Kn = lambda / (density_scale L_kn): vacuum reads as the free-molecular edge */
    /* a denormal density_scale can make the product 0: -inf as for vacuum, as the Python core */
    double scaled_length = aero ? aero->knudsen_length * density_scale : 0.0;
    model->log10_kn_length = aero ? (model->has_aero && scaled_length > 0.0 ? log10(scaled_length) : -INFINITY)
                                  : 0.0;
    model->c_a_scale = aero_scales[0];
    model->c_n_scale = aero_scales[1];
    model->c_m_scale = aero_scales[2];
    model->has_propellant = propellant != NULL;
    memset(&model->propellant, 0, sizeof model->propellant);
    memset(&model->loaded_mass, 0, sizeof model->loaded_mass);
    if (propellant != NULL) {
        model->propellant = *propellant;
        rv_loaded_mass(&model->loaded_mass, m, x_cm, Ixx, I, model->I_cm, propellant);
    }
}

void rv_model_coefficients(const FlightModel *model, double alpha_rad, double log10_kn, double out[6])
{
    rv_aero_coefficients(model->aero, alpha_rad, log10_kn, out);
    out[0] = out[0] * model->c_a_scale;
    out[1] = out[1] * model->c_n_scale;
    out[2] = out[2] * model->c_m_scale;
}
