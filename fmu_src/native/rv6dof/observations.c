/* Observations (SI): altitude geodetic on a round Earth; speed, alpha, Mach and
   qbar relative to the air (the Earth, no wind). x_cp from o, positive toward the
   nose; static margin (x_cm - x_cp) / L, x_cm the current one. F_Ax is F_Ax_aero
   plus the thrust applied. At alpha = 0 (C_m / C_N = 0/0) x_cp is
   taken at the first alpha node. The model always has a database here (the FMU
   loads one). The state is inside the domain, so no round-Earth term raises. */
#include "numerics.h"
#include "observations.h"

#include <math.h>

#include "loads.h"

/* The knudsen output's largest value (observations.KNUDSEN_MAX): vacuum reads 1e300, never inf. */
#define KNUDSEN_MAX 1e300

/* lambda / (density_scale L_kn), at most KNUDSEN_MAX (observations._knudsen). */
static double knudsen(double mean_free_path, const AeroTable *aero, const FlightModel *model)
{
    double scaled_length = aero->knudsen_length * model->density_scale;
    double kn = scaled_length > 0.0 ? mean_free_path / scaled_length : KNUDSEN_MAX;
    return kn <= KNUDSEN_MAX ? kn : KNUDSEN_MAX;
}

/* (altitude m, velocity relative to the air in N m/s), as the equations of motion see them. */
static void air_state(const double state[STATE_SIZE], const FlightModel *model, double *altitude,
                      double air_n[3])
{
    if (!model->has_earth) {
        *altitude = -state[2];
        air_n[0] = state[5];
        air_n[1] = state[6];
        air_n[2] = state[7];
        return;
    }
    double psi = state[3], theta = state[4], u = state[5], v = state[6], w = state[7];
    const double trig[4] = {cos(psi), sin(psi), cos(theta), sin(theta)}, velocity_n[3] = {u, v, w};
    double gravity_n[3];
    (void)rv_round_earth_terms(&model->earth, state, trig, velocity_n, trig[2] * u + trig[3] * w, altitude,
                               gravity_n, air_n);
}

/* axis[0] * v[0] + axis[1] * v[1] + axis[2] * v[2], left to right, as rv6dof.observations
   (no leading 0 +: a -0.0 component stays -0.0, which atan2 of the heading sees). */
static double python_sum_of_products(const double x[3], const double y[3])
{
    return x[0] * y[0] + x[1] * y[1] + x[2] * y[2];
}

void rv_ground_track(const double state[STATE_SIZE], const FlightModel *model, const double air_n[3],
                     double time_s, double out[4])
{
    double psi = state[3], theta = state[4];
    double cp = cos(psi), sp = sin(psi), ct = cos(theta), st = sin(theta);
    double u = air_n[0], v = air_n[1], w = air_n[2];
    double along = ct * u + st * w;
    const double velocity[3] = {cp * along - sp * v, sp * along + cp * v, -st * u + ct * w};  /* I0 (flat: I) */
    double latitude, lon, v_n, v_e, v_d;
    if (!model->has_earth) {
        latitude = model->site[0];
        lon = model->site[1];
        v_n = velocity[0]; v_e = velocity[1]; v_d = velocity[2];
    } else {
        double rho[3], altitude, north[3], east[3], down[3];
        rv_from_centre(&model->earth, state, rho);
        (void)rv_geodetic(&model->earth, rho, &latitude, &altitude);
        lon = rv_longitude(&model->earth, rho, time_s);
        rv_local_north_east_down(&model->earth, rho, latitude, north, east, down);
        v_n = python_sum_of_products(north, velocity);
        v_e = python_sum_of_products(east, velocity);
        v_d = python_sum_of_products(down, velocity);
    }
    out[0] = latitude;
    out[1] = lon;
    out[2] = atan2(-v_d, sqrt(v_n * v_n + v_e * v_e));
    out[3] = atan2(v_e, v_n);
}

void rv_propulsion_outputs(const FlightModel *model, double thrust, double propellant, double f_aero,
                           double out[PROPULSION_OUTPUTS])
{
    double mass[4], applied;
    if (!model->has_propellant) {
        mass[0] = model->m; mass[1] = model->x_cm; mass[2] = model->Ixx; mass[3] = model->I;
        applied = thrust;
        propellant = 0.0;
    } else {
        rv_loaded_properties(&model->loaded_mass, propellant, mass);
        applied = propellant > 0.0 ? thrust : 0.0;
    }
    out[0] = f_aero;
    out[1] = applied;
    out[2] = (f_aero + applied) / mass[0];
    out[3] = mass[0];
    out[4] = propellant;
    out[5] = mass[1];
    out[6] = mass[2];
    out[7] = mass[3];
}

void rv_observe(const double state[STATE_SIZE], const FlightModel *model, double thrust, double time_s,
                double propellant, double out[OBSERVATION_SIZE])
{
    double altitude, air_n[3];
    air_state(state, model, &altitude, air_n);
    AirDataAndLoads loads;
    rv_air_data_and_loads(altitude, air_n[0], air_n[1], air_n[2], state[8], state[9], state[10], 0.0,
                          model, &loads);
    double *propulsion = out + 15;
    rv_propulsion_outputs(model, thrust, propellant, loads.f_x, propulsion);
    double x_cm = propulsion[5];
    double air[4];
    rv_atmosphere_at(model->atmosphere, altitude, air);
    double a = air[2], mean_free_path = air[3];
    const AeroTable *aero = model->aero;
    double coefficients[6];
    const double *used = loads.coefficients;
    double first = rv_first_alpha_rad(aero);
    if (loads.alpha < first * 1e-6) {
        rv_model_coefficients(model, first, loads.log10_kn, coefficients);
        used = coefficients;
    } else if (!loads.has_coefficients) {  /* no loads without air, but x_cp is still the table's */
        rv_model_coefficients(model, loads.alpha, loads.log10_kn, coefficients);
        used = coefficients;
    }
    double x_cp = rv_centre_of_pressure(used[1], used[2], model);
    out[0] = altitude;
    out[1] = loads.speed;
    out[2] = loads.alpha;
    out[3] = loads.speed / a;
    out[4] = loads.qbar;
    out[5] = knudsen(mean_free_path, aero, model);
    out[6] = loads.f_x + propulsion[1];
    out[7] = loads.f_y;
    out[8] = loads.f_z;
    out[9] = x_cp;
    out[10] = (x_cm - x_cp) / aero->vehicle_length;
    rv_ground_track(state, model, air_n, time_s, out + 11);
}
