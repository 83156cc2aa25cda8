"""Small builders shared by the physics tests."""

from rv6dof.aero_database import aero_table_from_dict, analytic_database
from rv6dof.model import Environment, FlightModel
from rv6dof.vehicle import MassProperties


def analytic_model(atmosphere, *, m=150.0, x_cm=0.0, Ixx=2.5, I=15.0, g0=0.0,
                   inverse_square=False, density_scale=1.0, **coefficients) -> FlightModel:
    """A FlightModel on the analytic database (C_N = C_Na sin a, C_m = C_ma sin a)."""
    aero = aero_table_from_dict(analytic_database(**coefficients)) if coefficients else None
    environment = Environment(atmosphere, density_scale=density_scale, g0=g0,
                              inverse_square_gravity=inverse_square)
    return FlightModel(MassProperties(m, x_cm, Ixx, I), aero, environment, reference_station=0.91)
