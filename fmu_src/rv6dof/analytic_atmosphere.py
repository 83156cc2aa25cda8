"""Closed-form atmospheres for tests and studies (same interface as AtmosphereTable).

`at(h)` returns (density kg/m^3, temperature K, speed of sound m/s,
mean free path m). The mean free path scales as 1/density from its value at
the reference density, as it does for a gas of fixed composition.
"""

from dataclasses import dataclass
from math import exp


@dataclass(frozen=True, slots=True)
class ExponentialAtmosphere:
    """rho = rho0 exp(-h / scale_height), isothermal (Allen-Eggers, NACA 1381)."""

    rho0: float
    scale_height: float
    temperature: float = 250.0
    speed_of_sound: float = 317.0
    mean_free_path0: float = 6.6e-8

    def at(self, altitude_m: float) -> tuple[float, float, float, float]:
        ratio = exp(-altitude_m / self.scale_height)
        return (self.rho0 * ratio, self.temperature, self.speed_of_sound,
                self.mean_free_path0 / ratio)

    def density(self, altitude_m: float) -> float:
        return self.rho0 * exp(-altitude_m / self.scale_height)


@dataclass(frozen=True, slots=True)
class ConstantAtmosphere:
    """The same air at every altitude (small-oscillation closed forms)."""

    rho: float
    temperature: float = 250.0
    speed_of_sound: float = 317.0
    mean_free_path: float = 1e-3

    def at(self, altitude_m: float) -> tuple[float, float, float, float]:
        return (self.rho, self.temperature, self.speed_of_sound, self.mean_free_path)

    def density(self, altitude_m: float) -> float:
        return self.rho
