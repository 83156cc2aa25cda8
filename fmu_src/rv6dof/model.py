"""The flight model: one vehicle in one environment, with derived constants.

Everything the equations of motion need, flattened into plain floats so the
hot loop reads attributes, not nested objects.
"""

from dataclasses import dataclass, field
from math import log10

from .aero_database import AeroTable
from .gravity import STANDARD_GRAVITY
from .vehicle import MassProperties


@dataclass(frozen=True, slots=True)
class Environment:
    """Atmosphere (any object with `at(h) -> (rho, T, a, lambda)`), a density
    scale factor (0 = vacuum), and gravity g0 (m/s^2), inverse-square or uniform."""

    atmosphere: object
    density_scale: float = 1.0
    g0: float = STANDARD_GRAVITY
    inverse_square_gravity: bool = True


@dataclass(frozen=True, slots=True)
class FlightModel:
    """Vehicle mass properties, its aerodynamics and its environment.

    reference_station: distance of point o behind the nose (m). aero None
    means no aerodynamic loads (vacuum flight).
    """

    mass: MassProperties
    aero: AeroTable | None
    environment: Environment
    reference_station: float = 0.91
    # Derived constants (filled in __post_init__).
    m: float = field(init=False)
    x_cm: float = field(init=False)
    Ixx: float = field(init=False)
    I_cm: float = field(init=False)
    area: float = field(init=False)
    ref_length: float = field(init=False)
    moment_shift: float = field(init=False)
    log10_kn_length: float = field(init=False)
    has_aero: bool = field(init=False)

    def __post_init__(self):
        put = object.__setattr__
        put(self, "m", float(self.mass.m))
        put(self, "x_cm", float(self.mass.x_cm))
        put(self, "Ixx", float(self.mass.Ixx))
        put(self, "I_cm", float(self.mass.I_cm))
        aero = self.aero
        has_aero = aero is not None and self.environment.density_scale > 0.0
        put(self, "has_aero", has_aero)
        put(self, "area", aero.area if aero else 0.0)
        put(self, "ref_length", aero.ref_length if aero else 1.0)
        # C_m,o = C_m,db + C_N (s_db - s_o) / d  (docs/aero_database.md)
        put(self, "moment_shift",
            (aero.moment_station - self.reference_station) / aero.ref_length if aero else 0.0)
        put(self, "log10_kn_length", log10(aero.knudsen_length) if aero else 0.0)
