"""Derived flight quantities reported alongside the state (FMU outputs)."""

from .aero_database import AeroTable
from .loads import air_data_and_loads, centre_of_pressure
from .model import FlightModel

OBSERVATION_NAMES = ("altitude", "speed", "alpha_total", "mach", "qbar", "knudsen",
                     "F_Ax", "F_Ay", "F_Az", "x_cp", "static_margin")
OBSERVATION_UNITS = ("m", "m/s", "rad", "1", "Pa", "1", "N", "N", "N", "m", "1")
_NAN = float("nan")


def observe(state, model: FlightModel, thrust: float = 0.0) -> tuple[float, ...]:
    """Values of OBSERVATION_NAMES at `state`, SI units.

    x_cp from o, positive toward the nose; static margin (x_cm - x_cp) / L
    (positive: statically stable). At alpha = 0, where C_m / C_N is 0/0, x_cp
    is taken at the first alpha node (exact for the bilinear table, where both
    are linear there). x_cp, static margin and Kn are NaN without a database.
    """
    altitude = -state[2]
    u, v, w, p_bar, q, r = state[5:11]
    (f_x, f_y, f_z, _m_x, _m_y, _m_z, speed, qbar, alpha, log10_kn,
     coefficients) = air_data_and_loads(altitude, u, v, w, p_bar, q, r, thrust, model)
    _rho, _temperature, a, mean_free_path = model.environment.atmosphere.at(altitude)
    aero = model.aero
    if aero is None:
        return (altitude, speed, alpha, speed / a, qbar, _NAN, f_x, f_y, f_z, _NAN, _NAN)
    if alpha < aero.first_alpha_rad * 1e-6:
        coefficients = model.coefficients(aero.first_alpha_rad, log10_kn)
    elif coefficients is None:  # no loads without air, but x_cp is still the table's
        coefficients = model.coefficients(alpha, log10_kn)
    x_cp = centre_of_pressure(coefficients[1], coefficients[2], model)
    return (altitude, speed, alpha, speed / a, qbar, _knudsen(mean_free_path, aero, model),
            f_x, f_y, f_z, x_cp, (model.x_cm - x_cp) / aero.vehicle_length)


def _knudsen(mean_free_path: float, aero: AeroTable, model: FlightModel) -> float:
    """lambda / (density_scale L_kn); +inf in vacuum (density_scale 0)."""
    scaled_length = aero.knudsen_length * model.density_scale
    return mean_free_path / scaled_length if scaled_length > 0.0 else float("inf")
