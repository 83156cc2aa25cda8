/* Equations of motion of an axisymmetric vehicle in the nonrolling frame
   (mirror of rv6dof/dynamics.py; method Eq. 6 and 7):
     (X, Y, Z)' = C(psi, theta) (u, v, w), psi' = r / cos(theta), theta' = q
     p_bar' = M_Ax / Ixx, q' = (M_Ay + x_cm F_Az - Ixx p_bar r) / I_cm + p r, ...
   with p = -r tan(theta). */
#include "numerics.h"
#include "dynamics.h"

#include <math.h>

#include "gravity.h"
#include "loads.h"

int state_derivative(const double state[STATE_SIZE], const FlightModel *model, double thrust,
                     double out[STATE_SIZE])
{
    double z = state[2], psi = state[3], theta = state[4], u = state[5], v = state[6], w = state[7];
    double p_bar = state[8], q = state[9], r = state[10];
    if (isinf(psi) || isinf(theta)) return -1;  /* math.cos(inf): "math domain error" */
    double cos_psi = cos(psi), sin_psi = sin(psi);
    double cos_th = cos(theta), sin_th = sin(theta);
    double altitude = -z;
    double tan_th = sin_th / cos_th;
    double p = -r * tan_th;

    double g = gravity(altitude, model->g0, model->inverse_square_gravity);

    double f_x, f_y, f_z, m_x, m_y, m_z;
    if (model->has_aero) {
        AirDataAndLoads loads;
        air_data_and_loads(altitude, u, v, w, p_bar, q, r, thrust, model, &loads);
        f_x = loads.f_x; f_y = loads.f_y; f_z = loads.f_z;
        m_x = loads.m_x; m_y = loads.m_y; m_z = loads.m_z;
    } else {
        f_x = thrust; f_y = 0.0; f_z = 0.0; m_x = 0.0; m_y = 0.0; m_z = 0.0;
    }

    double m = model->m, x_cm = model->x_cm, i_xx = model->Ixx, i_cm = model->I_cm;
    double spin_momentum = i_xx * p_bar;
    double pitch_bracket = (m_y + x_cm * f_z - spin_momentum * r) / i_cm;  /* q' - p r */
    double yaw_bracket = (m_z - x_cm * f_y + spin_momentum * q) / i_cm;    /* r' + p q */
    double v_heading = cos_th * u + sin_th * w;
    out[0] = cos_psi * v_heading - sin_psi * v;
    out[1] = sin_psi * v_heading + cos_psi * v;
    out[2] = -sin_th * u + cos_th * w;
    out[3] = r / cos_th;
    out[4] = q;
    out[5] = f_x / m - g * sin_th - q * w + r * v + x_cm * (q * q + r * r);
    out[6] = f_y / m - r * u + p * w - x_cm * yaw_bracket;
    out[7] = f_z / m + g * cos_th - p * v + q * u + x_cm * pitch_bracket;
    out[8] = m_x / i_xx;
    out[9] = pitch_bracket + p * r;
    out[10] = yaw_bracket - p * q;
    return 0;
}
