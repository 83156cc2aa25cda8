"""A scenario's FMU parameter values checked with the FMUs' own rules, when it is loaded.

The vehicle FMU refuses a parameter outside its limits (rv6dof.interface), a
mass set that is not physical (rv6dof.vehicle) and a motor that is not
(rv6dof.propulsion: Isp > 0 with propellant, the propellant inside the body);
the thrust-law FMU its own (rv6dof.thrust_law). The same functions run here
on every component's values, so such a value is bad input (exit 2) naming the
key that gave it, before anything is flown, instead of a failed first step.
"""

import math
from pathlib import Path

from rv6dof import interface, thrust_law
from rv6dof.aero_database import AeroDatabaseError, load_aero_database
from rv6dof.assembly import cached_table
from rv6dof.propulsion import Propellant
from rv6dof.vehicle import MassProperties

from ..paths import COMPONENT_FMUS, DEFAULT_AERO_DATABASE

SHARED_KEYS = {
    "h0": "initial_state.altitude_ft",
    "u0": "initial_state.speed_m_s", "v0": "initial_state.speed_m_s", "w0": "initial_state.speed_m_s",
    "theta0": "initial_state.flight_path_angle_deg",
    "psi0": "initial_state.psi_deg",
    "p_bar0": "initial_state.p_bar_rad_s", "q0": "initial_state.q_rad_s", "r0": "initial_state.r_rad_s",
    "latitude0": "initial_state.latitude_deg", "longitude0": "initial_state.longitude_deg",
    "density_scale": "environment.density_scale", "g0": "environment.g0",
    "max_step": "experiment.max_step_s",
}
"""The scenario key that sets each vehicle FMU parameter shared by every vehicle."""


def fmu_parameter_problems(scenario) -> list[tuple[str, str]]:
    """(key path, reason) for each component value its FMU would refuse (each reported once).

    A value a component gives is blamed on its own key (Component.origins); a shared
    one on the scenario key that sets it (SHARED_KEYS)."""
    found: dict[tuple[str, str], None] = {}
    for name, component in scenario.components.items():
        if component.is_vehicle:
            problems = vehicle_problems({**interface.DEFAULTS, **scenario.fmu_parameters(name)})
        elif is_thrust_law(component.fmu):
            problems = thrust_law_problems(component.parameters)
        else:
            continue
        for parameter, reason in problems:
            where = component.origins.get(parameter) or SHARED_KEYS.get(parameter) or f"components.{name}"
            found[(where, reason)] = None
    return list(found)


def vehicle_problems(values: dict) -> list[tuple[str, str]]:
    """(parameter, reason) the vehicle FMU would give for these values (all of them set)."""
    found = [(v.name, problem) for v in interface.REAL_PARAMETERS
             if (problem := interface.limit_problem(v, float(values[v.name])))]
    if found:
        return found
    found = [(_parameter(p), p) for p in MassProperties.from_design(values).problems()]
    length = _vehicle_length(values["aero_database"])
    found += [(_parameter(p), p) for p in
              Propellant.from_parameters(values).problems(values["reference_station"], length)]
    return found


def thrust_law_problems(parameters: dict) -> list[tuple[str, str]]:
    """(parameter, reason) the thrust-law FMU would give for these values."""
    values = {v.name: v.default for v in thrust_law.VARIABLES if v.causality == "parameter"}
    values.update(parameters)
    mode, thrust_max = values["mode"], values["thrust_max"]
    if not isinstance(mode, str):
        return [("mode", f"mode = {mode!r} must be a string")]
    if isinstance(thrust_max, (bool, str)):
        return [("thrust_max", f"thrust_max = {thrust_max!r} must be a number")]
    return [(_parameter(p), p.removeprefix("parameter "))
            for p in thrust_law.parameter_problems(mode, float(thrust_max))]


def is_thrust_law(fmu: Path | None) -> bool:
    """True for the project's thrust-law FMU (build/ThrustLaw.fmu)."""
    return fmu is not None and Path(fmu).resolve() == COMPONENT_FMUS["thrust_law"].resolve()


def _parameter(reason: str) -> str:
    """The parameter a reason starts with ('m = ...', 'parameter mode = ...', 'I - m x_cm^2 ...')."""
    return reason.removeprefix("parameter ").split(" ", 1)[0]


def _vehicle_length(database: str) -> float:
    """The body's length (m) from its aero database; inf when it cannot be read (the FMU
    reports that database itself, and no station is then refused here)."""
    try:
        return float(cached_table(load_aero_database, Path(database or DEFAULT_AERO_DATABASE)).vehicle_length)
    except (OSError, AeroDatabaseError, ValueError):
        return math.inf
