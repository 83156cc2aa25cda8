"""Aerodynamic loads on the vehicle, N components, moments about point o.

Source: the project's reference equations ("Aerodynamic loads (no wind)").
    V = |(u, v, w)|, qbar = rho V^2 / 2, alpha_t = atan2(sqrt(v^2 + w^2), u)
    F_Ax = -qbar A C_A + T,  F_N = qbar A C_N,
    F_Ay = -F_N v / sqrt(v^2 + w^2),  F_Az = -F_N w / sqrt(v^2 + w^2)
    M_Ay = -x_cp F_Az + qbar A d (d / 2V) C_mq q,
    M_Az =  x_cp F_Ay + qbar A d (d / 2V) C_mq r,
    M_Ax =  qbar A d (d / 2V) C_lp p_bar + qbar A d C_l0
with x_cp C_N = C_m,o d, C_m,o the pitching moment coefficient about o.
"""

from math import atan2, log10, sqrt

from .model import FlightModel


def air_data(altitude_m: float, u: float, v: float, w: float, model: FlightModel):
    """(rho, a, lambda, V, qbar, alpha_t, crossflow, log10 Kn) at the vehicle.

    rho already carries the environment's density scale. SI units, alpha in rad.
    """
    rho, _temperature, a, mean_free_path = model.environment.atmosphere.at(altitude_m)
    rho *= model.environment.density_scale
    crossflow = sqrt(v * v + w * w)
    speed_sq = u * u + crossflow * crossflow
    log10_kn = log10(mean_free_path) - model.log10_kn_length if mean_free_path > 0.0 else 99.0
    return (rho, a, mean_free_path, sqrt(speed_sq), 0.5 * rho * speed_sq,
            atan2(crossflow, u), crossflow, log10_kn)


def aerodynamic_loads(altitude_m, u, v, w, p_bar, q, r, thrust, model: FlightModel):
    """(F_Ax, F_Ay, F_Az, M_Ax, M_Ay, M_Az) in N and N m, N components, about o."""
    if not model.has_aero:
        return (thrust, 0.0, 0.0, 0.0, 0.0, 0.0)
    air = air_data(altitude_m, u, v, w, model)
    return loads_from(air, model.aero.coefficients(air[5], air[7]), v, w, p_bar, q, r, thrust, model)


def loads_from(air, coefficients, v, w, p_bar, q, r, thrust, model: FlightModel):
    """Loads from `air_data` output and table coefficients (see aerodynamic_loads)."""
    _rho, _a, _mfp, speed, qbar, _alpha, crossflow, _log10_kn = air
    if qbar <= 0.0:
        return (thrust, 0.0, 0.0, 0.0, 0.0, 0.0)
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
        return (thrust - qa * c_a, -normal * v, -normal * w,
                m_x, m_y + static * w, m_z - static * v)
    return (thrust - qa * c_a, 0.0, 0.0, m_x, m_y, m_z)


def centre_of_pressure(c_n: float, c_m: float, model: FlightModel) -> float:
    """x_cp (m from o, positive toward the nose) = C_m,o d / C_N; NaN where C_N = 0."""
    if c_n == 0.0:
        return float("nan")
    return (c_m / c_n + model.moment_shift) * model.ref_length
