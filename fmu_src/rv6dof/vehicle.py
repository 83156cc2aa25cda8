"""Mass properties of an axisymmetric vehicle: the dry vehicle's (a motor's propellant
adds to them, rv6dof.propulsion)."""

from collections.abc import Mapping
from dataclasses import dataclass
from math import isfinite


def transfer_inertia(m: float, x_cm: float) -> float:
    """m x_cm^2 (kg m^2): what the transverse inertia about o exceeds I_cm by (parallel axes)."""
    return m * x_cm * x_cm


@dataclass(frozen=True, slots=True)
class MassProperties:
    """Mass m (kg), centre of mass x_cm (m, from o, positive toward the nose),
    axial inertia Ixx (kg m^2) and transverse inertia I ABOUT POINT o (kg m^2).
    """

    m: float
    x_cm: float
    Ixx: float
    I: float  # noqa: E741 (the method's symbol for the transverse inertia about o)

    @classmethod
    def from_design(cls, design: Mapping[str, float]) -> "MassProperties":
        """From a mapping with keys m, x_cm, Ixx and I (an FMU parameter set or a design)."""
        return cls(design["m"], design["x_cm"], design["Ixx"], design["I"])

    @staticmethod
    def inertia_about_o(m: float, x_cm: float, i_cm: float) -> float:
        """I (kg m^2) about o of a vehicle whose transverse inertia about its centre of mass is i_cm."""
        return i_cm + transfer_inertia(m, x_cm)

    @property
    def I_cm(self) -> float:
        """Transverse moment of inertia about the centre of mass, I - m x_cm^2 (kg m^2)."""
        return self.I - transfer_inertia(self.m, self.x_cm)

    @property
    def inertia_ratio(self) -> float:
        """Ixx / I_cm, the ratio that sets the coning motion (method Eq. 13)."""
        return self.Ixx / self.I_cm

    def problems(self) -> list[str]:
        """Every reason this set is not physical; empty when it is valid."""
        found = [f"{name} = {value!r} is not finite"
                 for name, value in (("m", self.m), ("x_cm", self.x_cm),
                                     ("Ixx", self.Ixx), ("I", self.I))
                 if not isfinite(value)]
        if found:
            return found
        if self.m <= 0:
            found.append(f"m = {self.m!r} must be > 0 kg")
        if self.Ixx <= 0:
            found.append(f"Ixx = {self.Ixx!r} must be > 0 kg m^2")
        if self.I_cm <= 0:
            found.append(f"I - m x_cm^2 = {self.I_cm!r} (I = {self.I!r}, m = {self.m!r}, "
                         f"x_cm = {self.x_cm!r}) must be > 0 kg m^2")
        return found
