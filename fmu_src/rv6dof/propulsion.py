"""Propellant and mass flow of a thrust augmentation motor (quasi-static variable mass).

Source: docs/equations.md ("Variable mass and thrust"). The motor burns
propellant of mass m_p (kg) stored at station x_p (m from o, positive toward
the nose), with radii of gyration k_xx (axial) and k (transverse, about its
own centre of mass), at the mass flow

    m_p' = -T / (Isp g_std),   g_std = 9.80665 m/s^2 (standard gravity, whatever g0),

T >= 0 (N) along the axis through o. The vehicle's mass properties are the dry
(inert) ones plus the remaining propellant's:

    m = m_dry + m_p,   x_cm = (m_dry x_cm,dry + m_p x_p) / m,
    Ixx = Ixx_dry + m_p k_xx^2,   I (about o) = I_dry + m_p (k^2 + x_p^2).

Quasi-static: the equations of motion are those of a rigid body with the
current mass properties (no jet damping, no internal flow, no rate of change
of inertia terms); docs/equations.md states the size of what is left out.
"""

from dataclasses import dataclass

from .gravity import STANDARD_GRAVITY
from .vehicle import MassProperties

PROPULSION_PARAMETERS = ("propellant_mass", "specific_impulse", "propellant_station",
                         "propellant_kxx", "propellant_k")


@dataclass(frozen=True, slots=True)
class Propellant:
    """The motor's propellant: mass at t = 0 (kg), specific impulse (s), station x_p
    (m from o, + toward the nose) and radii of gyration k_xx, k (m; 0 = point mass)."""

    mass: float
    specific_impulse: float
    station: float
    kxx: float = 0.0
    k: float = 0.0

    @classmethod
    def from_parameters(cls, values) -> "Propellant":
        return cls(values["propellant_mass"], values["specific_impulse"], values["propellant_station"],
                   values["propellant_kxx"], values["propellant_k"])

    @property
    def exhaust_velocity(self) -> float:
        """Isp g_std (m/s): thrust per unit mass flow."""
        return self.specific_impulse * STANDARD_GRAVITY

    def problems(self, reference_station: float, vehicle_length: float) -> list[str]:
        """Every reason this propellant is not physical for a body that reaches from the nose
        (x = reference_station) to the base (x = reference_station - vehicle_length)."""
        found = []
        if self.mass < 0.0:
            found.append(f"propellant_mass = {self.mass!r} must be >= 0 kg")
        for name, value in (("propellant_kxx", self.kxx), ("propellant_k", self.k)):
            if value < 0.0:
                found.append(f"{name} = {value!r} must be >= 0 m")
        if self.mass > 0.0:
            if self.specific_impulse <= 0.0:
                found.append(f"specific_impulse = {self.specific_impulse!r} must be > 0 s "
                             f"when propellant_mass = {self.mass!r} > 0")
            base = reference_station - vehicle_length
            if not base <= self.station <= reference_station:
                found.append(f"propellant_station = {self.station!r} m is outside the body: it must lie "
                             f"between the base ({base!r} m) and the nose ({reference_station!r} m), "
                             "measured from o toward the nose")
        return found


class LoadedMass:
    """The mass properties of the dry vehicle plus m_p of propellant, as the equations of
    motion use them: loaded(m_p) -> (m, x_cm, Ixx, I_cm), I_cm about the current centre of mass."""

    __slots__ = ("dry", "dry_tuple", "_m", "_moment", "_ixx", "_i_o", "_x_p", "_kxx_sq", "_transverse")

    def __init__(self, dry: MassProperties, propellant: Propellant):
        self.dry = dry
        self.dry_tuple = (float(dry.m), float(dry.x_cm), float(dry.Ixx), float(dry.I_cm))
        self._m, self._ixx, self._i_o = float(dry.m), float(dry.Ixx), float(dry.I)
        self._moment = self._m * float(dry.x_cm)
        self._x_p = float(propellant.station)
        self._kxx_sq = propellant.kxx * propellant.kxx
        self._transverse = propellant.k * propellant.k + self._x_p * self._x_p  # k^2 + x_p^2

    def loaded(self, m_p: float) -> tuple[float, float, float, float]:
        """(m, x_cm, Ixx, I_cm) with m_p (kg) of propellant; exactly the dry values at m_p = 0."""
        if m_p == 0.0:
            return self.dry_tuple
        m = self._m + m_p
        x_cm = (self._moment + m_p * self._x_p) / m
        return (m, x_cm, self._ixx + m_p * self._kxx_sq,
                self._i_o + m_p * self._transverse - m * x_cm * x_cm)

    def properties(self, m_p: float) -> MassProperties:
        """The MassProperties (I about o) with m_p (kg) of propellant."""
        if m_p == 0.0:
            return self.dry
        m, x_cm, i_xx, _i_cm = self.loaded(m_p)
        return MassProperties(m, x_cm, i_xx, self._i_o + m_p * self._transverse)


def thrust_problem(thrust: float) -> str | None:
    """Why a motor cannot give `thrust` (N), or None."""
    if thrust < 0.0:
        return f"input thrust = {thrust!r} N must be >= 0 N for a motor (propellant_mass > 0): it cannot pull"
    return None
