"""Names and units shared by the scenario's sections."""

from ..errors import shown

FT = 0.3048
"""Metres per foot (altitude_ft keys)."""

DESIGN_PARAMETERS = ("m", "x_cm", "Ixx", "I")
"""The candidate's design: mass (kg), centre of mass from o (m), roll and transverse inertia (kg m^2)."""

FREE_PARAMETERS = DESIGN_PARAMETERS + ("propellant_mass", "propellant_station")
"""What optimization.free may name: the dry design and the motor's propellant mass and station."""


def mass_property_problems(values: dict) -> list[tuple[str, str]]:
    """(parameter, reason) for each value of a design the vehicle FMU would refuse: the mass-property
    rules (m > 0, Ixx > 0, I - m x_cm^2 > 0), then the FMU's limits on each other Real parameter
    given (fmu_parameters.limit_problems; a name that is none is not judged here).

    The one check of design values, wherever they are given: vehicle.parameters,
    components.<name>.parameters, --set, --result and the API's design. Overflow-safe (a huge
    x_cm gives I_cm = -inf, not an exception).
    """
    from .fmu_parameters import limit_problems  # here: the command-line parser imports this module's names

    problems = [(name, f"{shown(values[name])} must be > 0") for name in ("m", "Ixx")
                if name in values and not values[name] > 0]
    if {"m", "x_cm", "I"} <= values.keys():
        transverse = values["I"] - values["m"] * values["x_cm"] * values["x_cm"]
        if not transverse > 0:
            problems.append(("I", f"{shown(values['I'])}: I - m x_cm^2 must be > 0 "
                                  f"(m = {shown(values['m'])}, x_cm = {shown(values['x_cm'])})"))
    broken = {name for name, _ in problems}
    return problems + [(name, reason) for name, reason in limit_problems(values) if name not in broken]
