/* Equations of motion of an axisymmetric vehicle in the nonrolling frame
   (mirror of rv6dof/dynamics.py; method Eq. 6 and 7):
     (X, Y, Z)' = C(psi, theta) (u, v, w), psi' = r / cos(theta), theta' = q
     p_bar' = M_Ax / Ixx, q' = (M_Ay + x_cm F_Az - Ixx p_bar r) / I_cm + p r, ...
   with p = -r tan(theta). On a round Earth (rv6dof.earth) gravity, altitude and
   the air's velocity come from round_earth_terms; the equations are the same. */
#include "numerics.h"
#include "dynamics.h"

#include <math.h>

#include "gravity.h"
#include "loads.h"

/* N components C(psi, theta)^T x of a vector with I0 components x; trig as below. */
static void to_n(const double x[3], const double trig[4], double out[3])
{
    double cos_psi = trig[0], sin_psi = trig[1], cos_th = trig[2], sin_th = trig[3];
    double along = cos_psi * x[0] + sin_psi * x[1];  /* horizontal component along psi */
    out[0] = cos_th * along - sin_th * x[2];
    out[1] = -sin_psi * x[0] + cos_psi * x[1];
    out[2] = sin_th * along + cos_th * x[2];
}

int rv_round_earth_terms(const RoundEarth *earth, const double position[3], const double trig[4],
                         const double velocity_n[3], double v_heading, double *altitude, double gravity_n[3],
                         double air_n[3])
{
    double cos_psi = trig[0], sin_psi = trig[1], cos_th = trig[2], sin_th = trig[3];
    double u = velocity_n[0], v = velocity_n[1], w = velocity_n[2];
    double rho[3], latitude, gravity_i0[3], air_i0[3];
    rv_from_centre(earth, position, rho);
    int status = rv_geodetic(earth, rho, &latitude, altitude);
    if (status != RV_OK) return status;
    const double velocity[3] = {cos_psi * v_heading - sin_psi * v, sin_psi * v_heading + cos_psi * v,
                                -sin_th * u + cos_th * w};
    status = rv_gravitation(earth, rho, gravity_i0);
    if (status != RV_OK) return status;
    to_n(gravity_i0, trig, gravity_n);
    rv_air_velocity(earth, rho, velocity, air_i0);
    to_n(air_i0, trig, air_n);
    return RV_OK;
}

int rv_state_derivative(const double state[STATE_SIZE], const FlightModel *model, double thrust,
                        const double *mass, double out[STATE_SIZE])
{
    double psi = state[3], theta = state[4], u = state[5], v = state[6], w = state[7];
    double p_bar = state[8], q = state[9], r = state[10];
    if (isinf(psi) || isinf(theta)) return RV_MATH_DOMAIN_ERROR;  /* math.cos(inf) */
    double cos_psi = cos(psi), sin_psi = sin(psi);
    double cos_th = cos(theta), sin_th = sin(theta);
    double tan_th = sin_th / cos_th;
    double p = -r * tan_th;
    double v_heading = cos_th * u + sin_th * w;  /* horizontal velocity along psi, common to C's first two rows */

    double altitude, g_x, g_y, g_z, u_air, v_air, w_air;
    if (!model->has_earth) {  /* flat Earth: gravity g(h) along i3, h = -Z, air at rest in I */
        altitude = -state[2];
        double g = rv_gravity(altitude, model->g0, model->inverse_square_gravity);
        g_x = -g * sin_th; g_y = 0.0; g_z = g * cos_th;
        u_air = u; v_air = v; w_air = w;
    } else {
        const double trig[4] = {cos_psi, sin_psi, cos_th, sin_th}, velocity_n[3] = {u, v, w};
        double gravity_n[3], air_n[3];
        int status = rv_round_earth_terms(&model->earth, state, trig, velocity_n, v_heading, &altitude,
                                          gravity_n, air_n);
        if (status != RV_OK) return status;
        g_x = gravity_n[0]; g_y = gravity_n[1]; g_z = gravity_n[2];
        u_air = air_n[0]; v_air = air_n[1]; w_air = air_n[2];
    }

    double f_x, f_y, f_z, m_x, m_y, m_z;
    if (model->has_aero) {
        AirDataAndLoads loads;
        rv_air_data_and_loads(altitude, u_air, v_air, w_air, p_bar, q, r, thrust, model, &loads);
        f_x = loads.f_x; f_y = loads.f_y; f_z = loads.f_z;
        m_x = loads.m_x; m_y = loads.m_y; m_z = loads.m_z;
    } else {
        f_x = thrust; f_y = 0.0; f_z = 0.0; m_x = 0.0; m_y = 0.0; m_z = 0.0;
    }

    double m, x_cm, i_xx, i_cm;
    if (mass == NULL) {
        m = model->m; x_cm = model->x_cm; i_xx = model->Ixx; i_cm = model->I_cm;
    } else {
        m = mass[0]; x_cm = mass[1]; i_xx = mass[2]; i_cm = mass[3];
    }
    double spin_momentum = i_xx * p_bar;
    double pitch_bracket = (m_y + x_cm * f_z - spin_momentum * r) / i_cm;  /* q' - p r */
    double yaw_bracket = (m_z - x_cm * f_y + spin_momentum * q) / i_cm;    /* r' + p q */
    out[0] = cos_psi * v_heading - sin_psi * v;
    out[1] = sin_psi * v_heading + cos_psi * v;
    out[2] = -sin_th * u + cos_th * w;
    out[3] = r / cos_th;
    out[4] = q;
    out[5] = f_x / m + g_x - q * w + r * v + x_cm * (q * q + r * r);
    out[6] = f_y / m + g_y - r * u + p * w - x_cm * yaw_bracket;
    out[7] = f_z / m + g_z - p * v + q * u + x_cm * pitch_bracket;
    out[8] = m_x / i_xx;
    out[9] = pitch_bracket + p * r;
    out[10] = yaw_bracket - p * q;
    return RV_OK;
}
