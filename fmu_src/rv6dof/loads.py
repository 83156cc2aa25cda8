"""Air data and aerodynamic loads on the vehicle, N components, moments about point o.

Source: docs/equations.md ("Aerodynamic loads (no wind)").
    V = |(u, v, w)|, qbar = rho V^2 / 2, alpha_t = atan2(sqrt(v^2 + w^2), u)
    F_Ax = -qbar A C_A + T,  F_N = qbar A C_N,
    F_Ay = -F_N v / sqrt(v^2 + w^2),  F_Az = -F_N w / sqrt(v^2 + w^2)
    M_Ay = -x_cp F_Az + qbar A d (d / 2V) C_mq q,
    M_Az =  x_cp F_Ay + qbar A d (d / 2V) C_mq r,
    M_Ax =  qbar A d (d / 2V) C_lp p_bar + qbar A d C_l0
with x_cp C_N = C_m,o d, C_m,o the pitching moment coefficient about o.

`air_data_and_loads` is the one place these are computed: the equations of
motion call it four times per RK4 step, so it does air data and loads in one
pass (one atmosphere lookup, one table lookup), and the observations read the
air data and coefficients it returns alongside the loads.
"""

from math import atan2, sqrt

from .model import FlightModel


def air_data_and_loads(altitude_m, u, v, w, p_bar, q, r, thrust, model: FlightModel):
    """(F_Ax, F_Ay, F_Az, M_Ax, M_Ay, M_Az, V, qbar, alpha_t, log10_Kn, coefficients) at one state.

    Loads in N and N m (N components, moments about o; thrust (N) along n1 is in
    F_Ax), V in m/s, qbar in Pa, alpha_t in rad; Kn on the database's Kn length;
    coefficients: the table's (C_A, C_N, C_m, C_mq, C_lp, C_l0) used, or None.
    Without aerodynamics (model.has_aero false) or air (qbar <= 0) the loads
    are the thrust alone. rho carries the environment's density scale.
    """
    rho, log10_mean_free_path = model.air_lookup(altitude_m)
    rho *= model.density_scale
    crossflow_sq = v * v + w * w
    crossflow = sqrt(crossflow_sq)
    speed_sq = u * u + crossflow_sq
    speed = sqrt(speed_sq)
    qbar = 0.5 * rho * speed_sq
    alpha = atan2(crossflow, u)
    log10_kn = log10_mean_free_path - model.log10_kn_length
    if not model.has_aero or qbar <= 0.0:
        return (thrust, 0.0, 0.0, 0.0, 0.0, 0.0, speed, qbar, alpha, log10_kn, None)
    coefficients = model.coefficients(alpha, log10_kn)
    c_a, c_n, c_m, c_mq, c_lp, c_l0 = coefficients
    qa = qbar * model.area
    d = model.ref_length
    qad = qa * d
    damping = qad * d / (2.0 * speed)
    m_x = damping * c_lp * p_bar + qad * c_l0
    m_y = damping * c_mq * q
    m_z = damping * c_mq * r
    if crossflow > 0.0:
        static = qad * (c_m + c_n * model.moment_shift) / crossflow
        normal = qa * c_n / crossflow
        return (thrust - qa * c_a, -normal * v, -normal * w, m_x, m_y + static * w, m_z - static * v,
                speed, qbar, alpha, log10_kn, coefficients)
    return (thrust - qa * c_a, 0.0, 0.0, m_x, m_y, m_z, speed, qbar, alpha, log10_kn, coefficients)


def centre_of_pressure(c_n: float, c_m: float, model: FlightModel) -> float:
    """x_cp (m from o, positive toward the nose) = C_m,o d / C_N; NaN where C_N = 0."""
    if c_n == 0.0:
        return float("nan")
    return (c_m / c_n + model.moment_shift) * model.ref_length
