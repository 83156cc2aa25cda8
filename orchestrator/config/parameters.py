"""Names and units shared by the scenario's sections."""

from ..errors import shown

FT = 0.3048
"""Metres per foot (altitude_ft keys)."""

DESIGN_PARAMETERS = ("m", "x_cm", "Ixx", "I")
"""The candidate's design: mass (kg), centre of mass from o (m), roll and transverse inertia (kg m^2)."""

MOTOR_PARAMETERS = ("propellant_mass", "specific_impulse", "propellant_station", "propellant_kxx",
                    "propellant_k")
"""The vehicle's optional motor (docs/equations.md, "Variable mass and thrust"; SI, Isp in s)."""

FREE_PARAMETERS = DESIGN_PARAMETERS + ("propellant_mass", "propellant_station")
"""What optimization.free may name: the dry design and the motor's propellant mass and station."""

VEHICLE_PARAMETERS = DESIGN_PARAMETERS + ("reference_station", "aero_database") + MOTOR_PARAMETERS


def mass_property_problems(values: dict) -> list[tuple[str, str]]:
    """(parameter, reason) for each broken rule of a design: m > 0, Ixx > 0, I - m x_cm^2 > 0.

    Overflow-safe (a huge x_cm gives I_cm = -inf, not an exception).
    """
    problems = [(name, f"{shown(values[name])} must be > 0") for name in ("m", "Ixx")
                if name in values and not values[name] > 0]
    if {"m", "x_cm", "I"} <= values.keys():
        transverse = values["I"] - values["m"] * values["x_cm"] * values["x_cm"]
        if not transverse > 0:
            problems.append(("I", f"{shown(values['I'])}: I - m x_cm^2 must be > 0 "
                                  f"(m = {shown(values['m'])}, x_cm = {shown(values['x_cm'])})"))
    return problems
