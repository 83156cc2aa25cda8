"""Small builders shared by the physics tests."""

from pathlib import Path

from rv6dof.aero_database import aero_table_from_dict, analytic_database
from rv6dof.assembly import assemble
from rv6dof.model import Environment, FlightModel
from rv6dof.vehicle import MassProperties


def analytic_model(atmosphere, *, m=150.0, x_cm=0.0, Ixx=2.5, I=15.0, g0=0.0,  # noqa: E741
                   inverse_square=False, density_scale=1.0, **coefficients) -> FlightModel:
    """A FlightModel on the analytic database (C_N = C_Na sin a, C_m = C_ma sin a)."""
    aero = aero_table_from_dict(analytic_database(**coefficients)) if coefficients else None
    environment = Environment(atmosphere, density_scale=density_scale, g0=g0,
                              inverse_square_gravity=inverse_square)
    return FlightModel(MassProperties(m, x_cm, Ixx, I), aero, environment, reference_station=0.91)


ROOT = Path(__file__).resolve().parents[2]
ATMOSPHERE_DIR = ROOT / "models" / "atmosphere"
EXAMPLE_AERO = ROOT / "models" / "aero" / "example_sphere_cone.json"


def example_model(**values):
    """(FlightModel, initial state) of the FMU's defaults (the example's full-weight
    vehicle at its start) on the source tree's tables, with `values` overriding."""
    return assemble({"aero_database": str(EXAMPLE_AERO), **values}, ATMOSPHERE_DIR)
