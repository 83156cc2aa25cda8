"""A scenario's FMU parameter values checked with the FMUs' own rules, when it is loaded.

The vehicle FMU refuses a parameter outside its limits (rv6dof.interface), a
mass set that is not physical (rv6dof.vehicle) and a motor that is not
(rv6dof.propulsion: Isp > 0 with propellant, the propellant inside the body);
the thrust-law FMU its own (rv6dof.thrust_law), and an aero database or an
atmosphere table its loaders cannot read (rv6dof.aero_database, rv6dof.atmosphere).
The same functions run here on every component's values, in every experiment's
start and environment, and on the ends of the free parameters' bounds, so such a
value is bad input (exit 2) naming the key that gave it, before anything is
flown, instead of a failed first step.
"""

import dataclasses
import math
import re
from pathlib import Path

from rv6dof import interface, thrust_law
from rv6dof.aero_database import FORMAT_NAME, AeroDatabaseError, AeroTable, load_aero_database
from rv6dof.assembly import cached_table
from rv6dof.atmosphere import COLUMNS, REQUIRED_COLUMNS, AtmosphereTableError, load_atmosphere_table
from rv6dof.propulsion import Propellant
from rv6dof.table_file import TableFileError
from rv6dof.vehicle import MassProperties

from ..errors import shown
from ..paths import COMPONENT_FMUS, DEFAULT_AERO_DATABASE

SHARED_KEYS = {
    "X0": "initial_state", "Y0": "initial_state", "h0": "initial_state.altitude_ft",
    "u0": "initial_state.speed_m_s", "v0": "initial_state.speed_m_s", "w0": "initial_state.speed_m_s",
    "theta0": "initial_state.flight_path_angle_deg",
    "psi0": "initial_state.psi_deg",
    "p_bar0": "initial_state.p_bar_rad_s", "q0": "initial_state.q_rad_s", "r0": "initial_state.r_rad_s",
    "latitude0": "initial_state.latitude_deg", "longitude0": "initial_state.longitude_deg",
    "density_scale": "environment.density_scale", "g0": "environment.g0",
    "inverse_square_gravity": "environment.inverse_square_gravity",
    "atmosphere": "environment.atmosphere", "earth": "environment.body",
    "body_radius": "environment.body", "body_flattening": "environment.body", "body_gm": "environment.body",
    "body_j2": "environment.body", "body_rotation_rate": "environment.body",
    "max_step": "experiment.max_step_s",
}
"""The scenario key that sets each vehicle FMU parameter shared by every vehicle: every one
Scenario.fmu_parameters sets after a vehicle component's own values."""

REAL_PARAMETERS = {v.name: v for v in interface.REAL_PARAMETERS}
"""The vehicle FMU's Real parameters by name, with their limits (rv6dof.interface)."""


def shared_parameter_problem(name: str) -> str | None:
    """Why a vehicle's parameters (vehicle.parameters, components.<name>.parameters) cannot give
    `name`, or None: the scenario sets it for every vehicle from its own key (SHARED_KEYS), after
    the components' values, so a vehicle's value would never be flown. A design may give it."""
    key = SHARED_KEYS.get(name)
    if key is None:
        return None
    return f"{name} is the scenario's, not a vehicle's: {key} sets it for every vehicle component; give it there"


def limit_problems(values) -> list[tuple[str, str]]:
    """(parameter, reason) for each value of a vehicle FMU Real parameter outside the FMU's limits
    (rv6dof.interface.limit_problem, the FMU's own rule), in the order given; other names are
    not this rule's to judge."""
    return [(name, problem) for name, value in values.items()
            if (variable := REAL_PARAMETERS.get(name)) is not None
            and (problem := interface.limit_problem(variable, float(value)))]


def fmu_parameter_problems(scenario) -> list[tuple[str, str]]:
    """(key path, reason) for each component value its FMU would refuse (each reported once).

    A value a component gives is blamed on its own key (Component.origins); a shared
    one on the scenario key that sets it (SHARED_KEYS), inside experiments[i] when only
    that experiment's start or environment gives the FMU a value it refuses."""
    found: dict[tuple[str, str], None] = {}
    tables: dict = {}       # each table file read once, however many components and experiments name it
    for name, component in scenario.components.items():
        found.update(dict.fromkeys(_component_problems(scenario, name, component, tables)))
    shared = set(SHARED_KEYS.values())
    for i, e in enumerate(scenario.experiments):
        flown = dataclasses.replace(scenario, initial_state=e.initial_state, environment=dict(e.environment))
        names = [scenario.objective.candidate] + ([e.reference] if isinstance(e.reference, str) else [])
        for name in names:
            for where, reason in _component_problems(flown, name, scenario.components[name], tables):
                if (where, reason) not in found:
                    found[(f"experiments[{i}].{where}" if where in shared else where, reason)] = None
    for flight in scenario.flight_design.flights if scenario.flight_design else ():
        flown = dataclasses.replace(scenario, initial_state=flight.initial_state, environment=dict(flight.environment))
        candidate = scenario.objective.candidate
        for where, reason in _component_problems(flown, candidate, scenario.components[candidate], tables):
            if (where, reason) not in found:
                found[(f"flight_design: {flight.name}: {where}" if where in shared else where, reason)] = None
    return list(found)


def _component_problems(scenario, name: str, component, tables: dict) -> list[tuple[str, str]]:
    """(key path, reason) for each value of one component its FMU would refuse."""
    if component.is_vehicle:
        problems = vehicle_problems({**interface.DEFAULTS, **scenario.fmu_parameters(name)}, tables)
    elif is_thrust_law(component.fmu):
        problems = thrust_law_problems(component.parameters)
    else:
        return []
    return [(component.origins.get(parameter) or SHARED_KEYS.get(parameter) or f"components.{name}", reason)
            for parameter, reason in problems]


def bound_problems(name: str, bounds: tuple[float, float]) -> list[str]:
    """Why the vehicle FMU would refuse an end of a free parameter's bounds: the limit rule it
    applies to every value (rv6dof.interface.limit_problem); none for a name it has no limits for."""
    return [f"{side} {shown(value)} is outside the FMU's limits: {problem}"
            for side, value in zip(("lower", "upper"), bounds, strict=True)
            for _, problem in limit_problems({name: value})]


def vehicle_problems(values: dict, tables: dict | None = None) -> list[tuple[str, str]]:
    """(parameter, reason) the vehicle FMU would give for these values (all of them set);
    tables: what aero_table and atmosphere_problem gave for each file, to share between calls."""
    tables = {} if tables is None else tables
    found = limit_problems({name: values[name] for name in REAL_PARAMETERS})
    database, table = values["aero_database"], values.get("atmosphere", "")
    if ("aero_database", database) not in tables:
        tables[("aero_database", database)] = aero_table(database)
    if ("atmosphere", table) not in tables:
        tables[("atmosphere", table)] = atmosphere_problem(table)
    aero, problem = tables[("aero_database", database)]
    found += [("aero_database", problem)] if problem else []
    problem = tables[("atmosphere", table)]
    found += [("atmosphere", problem)] if problem else []
    if any(parameter in REAL_PARAMETERS for parameter, _ in found):
        return found
    found += [(_parameter(p), p) for p in MassProperties.from_design(values).problems()]
    length = aero.vehicle_length if aero is not None else math.inf  # no station refused without a body
    found += [(_parameter(p), p) for p in
              Propellant.from_parameters(values).problems(values["reference_station"], length)]
    return found


def aero_table(database: str) -> tuple[AeroTable | None, str | None]:
    """(the table, None) of an aero_database value ("" = the default database), or (None, why
    the FMU's loader refuses it). A file that is no trajmatch-aero database is not quoted."""
    path = Path(database or DEFAULT_AERO_DATABASE)
    try:
        return cached_table(load_aero_database, path), None
    except FileNotFoundError:
        return None, f"{path}: file not found"
    except RecursionError:
        return None, f"{path}: not a {FORMAT_NAME} database (nested too deeply)"
    except (OSError, TableFileError, AeroDatabaseError) as error:
        text = str(error)
        if f"{path}: format: " in text:     # JSON, not a database: its values are not for messages
            return None, f"{path}: not a {FORMAT_NAME} database (its format is not {FORMAT_NAME!r}; " \
                         "docs/aero_database.md)"
        return None, text if text.startswith(str(path)) else f"{path}: {text}"


_HEADER_PROBLEM = re.compile(r"^\s*line (\d+): header ", re.M)


def atmosphere_problem(table: str) -> str | None:
    """Why the FMU's loader refuses an atmosphere value ("" = the FMU's bundled table), or None.
    A file whose header is no atmosphere table's is not quoted (its lines are not for messages)."""
    if not str(table or "").strip():
        return None
    path = Path(table)
    try:
        cached_table(load_atmosphere_table, path)
    except FileNotFoundError:
        return f"{path}: file not found"
    except UnicodeDecodeError as error:
        return f"{path}: not UTF-8 text ({error.reason} at byte {error.start})"
    except (OSError, TableFileError, AtmosphereTableError) as error:
        header = _HEADER_PROBLEM.search(str(error))
        if header:
            return (f"{path}: not an atmosphere table: line {header.group(1)}, its header, does not name "
                    f"its columns (required: {', '.join(REQUIRED_COLUMNS)}; optional: "
                    f"{', '.join(c for c in COLUMNS if c not in REQUIRED_COLUMNS)})")
        text = str(error).replace("\n  ", " ")
        return text if text.startswith(str(path)) else f"{path}: {text}"
    return None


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

