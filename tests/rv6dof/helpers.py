"""Small builders shared by the physics tests."""

from pathlib import Path

from rv6dof.aero_database import aero_table_from_dict, analytic_database
from rv6dof.assembly import assemble, flight_model, with_defaults
from rv6dof.model import FlightModel


def analytic_model(atmosphere, *, m=150.0, x_cm=0.0, Ixx=2.5, I=15.0, g0=0.0,  # noqa: E741
                   inverse_square=False, density_scale=1.0, **coefficients) -> FlightModel:
    """The core's FlightModel (the FMU's defaults otherwise) on a closed-form atmosphere and
    the analytic database (C_N = C_Na sin a, C_m = C_ma sin a), or none (vacuum)."""
    aero = aero_table_from_dict(analytic_database(**coefficients)) if coefficients else None
    values = with_defaults({"m": m, "x_cm": x_cm, "Ixx": Ixx, "I": I, "g0": g0,
                            "inverse_square_gravity": inverse_square, "density_scale": density_scale})
    return flight_model(values, atmosphere, aero)


ROOT = Path(__file__).resolve().parents[2]
ATMOSPHERE_DIR = ROOT / "models" / "atmosphere"
EXAMPLE_AERO = ROOT / "models" / "aero" / "example_sphere_cone.json"


def example_model(**values):
    """(FlightModel, initial state) of the FMU's defaults (the example's full-weight
    vehicle at its start) on the source tree's tables, with `values` overriding."""
    return assemble({"aero_database": str(EXAMPLE_AERO), **values}, ATMOSPHERE_DIR)
