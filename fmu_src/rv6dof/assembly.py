"""The flight model and initial state from FMU-style parameter values and resources.

The one place the physics is assembled: the FMU slave, the orchestrator's
similarity analysis, the tests and the scripts all call `assemble` (or its
parts) with a mapping of parameter names (rv6dof.interface) to values, so
defaults and checks are stated once.
"""

from collections.abc import Mapping
from math import cos, sin
from pathlib import Path

from .aero_database import AeroDatabaseError, AeroTable, load_aero_database
from .atmosphere import AtmosphereTableError, load_atmosphere_table
from .bodies import SHAPES, body_from_parameters
from .domain import domain_problem
from .earth import RoundEarth, air_velocity, from_centre, round_earth
from .interface import DEFAULTS, INITIAL_STATE_PARAMETERS, REAL_PARAMETERS, choice_problem, limit_problem
from .model import Environment, FlightModel
from .propulsion import Propellant
from .table_file import TableFileError
from .vehicle import MassProperties

ATMOSPHERE_FILE = "us1976.csv"
DEFAULT_AERO_FILE = "example_sphere_cone.json"

_TABLE_CACHE: dict = {}
"""Parsed read-only tables keyed by (loader, path, mtime, size). An FMU reset
re-runs the slave's constructor, and re-parsing a database per trajectory
would cost more than flying it; the tables are immutable, so sharing them
between instances is safe."""


class ModelInputError(ValueError):
    """Parameters or resources that do not make a valid flight model; `problems` lists each."""

    def __init__(self, problems: list[str]):
        self.problems = problems
        super().__init__("; ".join(problems))


def with_defaults(values: Mapping) -> dict:
    """The interface's defaults overridden by `values` (unknown names are an error)."""
    unknown = sorted(set(values) - set(DEFAULTS))
    if unknown:
        raise ModelInputError([f"unknown parameter {name!r}" for name in unknown])
    return {**DEFAULTS, **values}


def parameter_problems(values: Mapping) -> list[str]:
    """Every invalid parameter, each naming the parameter and its value."""
    found = [problem for variable in REAL_PARAMETERS
             if (problem := limit_problem(variable, values[variable.name]))]
    if not found:
        found = MassProperties.from_design(values).problems()
    choice = choice_problem("earth", values["earth"])
    return [f"parameter {problem}" for problem in found + ([choice] if choice else [])]


def earth_of(values: Mapping) -> RoundEarth | None:
    """The round Earth (or body) the parameters select, or None for the flat Earth."""
    kind = values["earth"]
    if kind == "flat":
        return None
    custom = body_from_parameters(kind, values) if kind in SHAPES else None
    return round_earth(kind, values["latitude0"], values["longitude0"], values["g0"], custom)


def initial_state(values: Mapping, earth: RoundEarth | None = None) -> tuple[float, ...]:
    """The state vector at t = 0 from X0 ... r0 (Z = -h0).

    On a round Earth (u0, v0, w0) is the velocity relative to the Earth, in N;
    the state's is inertial: the Earth's rotation omega_e k x rho is added.
    """
    state = [float(values[name]) for name in INITIAL_STATE_PARAMETERS]
    state[2] = -state[2]
    if earth is not None and earth.omega != 0.0:
        state[5:8] = inertial_velocity(earth, state[:3], state[3], state[4], state[5:8])
    return tuple(state)


def inertial_velocity(earth: RoundEarth, position, psi: float, theta: float, relative_n) -> list[float]:
    """N components of the inertial velocity of a point moving at relative_n (N) over the Earth."""
    cp, sp, ct, st = cos(psi), sin(psi), cos(theta), sin(theta)
    u, v, w = relative_n
    along = ct * u + st * w
    relative = (cp * along - sp * v, sp * along + cp * v, -st * u + ct * w)
    rho = from_centre(earth, position)
    still_air = air_velocity(earth, rho, (0.0, 0.0, 0.0))  # -omega_e k x rho
    x, y, z = (a - b for a, b in zip(relative, still_air, strict=True))
    horizontal = cp * x + sp * y
    return [ct * horizontal - st * z, -sp * x + cp * y, st * horizontal + ct * z]


def flight_model(values: Mapping, atmosphere, aero: AeroTable | None) -> FlightModel:
    """The FlightModel of checked parameter values with the given tables."""
    environment = Environment(atmosphere, density_scale=values["density_scale"], g0=values["g0"],
                              inverse_square_gravity=bool(values["inverse_square_gravity"]),
                              earth=earth_of(values), site=(values["latitude0"], values["longitude0"]))
    scales = (values["C_A_scale"], values["C_N_scale"], values["C_m_scale"])
    propellant = Propellant.from_parameters(values) if values["propellant_mass"] > 0.0 else None
    return FlightModel(MassProperties.from_design(values), aero, environment, values["reference_station"], scales,
                       propellant)


def propellant_problems(values: Mapping, aero: AeroTable | None) -> list[str]:
    """Every invalid propulsion parameter (the body's length from the aero database)."""
    length = aero.vehicle_length if aero is not None else 0.0
    found = Propellant.from_parameters(values).problems(values["reference_station"], length)
    return [f"parameter {problem}" for problem in found]


def aero_database_path(name: str, resources: Path) -> Path:
    """The database file a value of the `aero_database` parameter names."""
    return table_path(name, resources, DEFAULT_AERO_FILE)


def _atmosphere_problem(name: str, path: Path, reason: str) -> str:
    """The message of an unreadable atmosphere table: the bundled one, or the parameter's."""
    if not str(name or "").strip():
        return f"atmosphere table {path}: {reason}"
    return f"parameter atmosphere = {name!r}: file {path} {reason}" if reason == "not found" else \
        f"parameter atmosphere = {name!r}: {reason}"


def table_path(name: str, resources: Path, default: str) -> Path:
    """The file a value of a table parameter names: absolute, or in the resources; empty = `default`."""
    name = str(name or "").strip() or default
    return Path(name) if Path(name).is_absolute() else Path(resources) / name


def load_tables(resources: Path, aero_database: str = "", atmosphere_file: str = ""):
    """(atmosphere, aero table) from an FMU resources folder; ModelInputError on failure.

    atmosphere_file: the `atmosphere` parameter ("" = the bundled US 1976 table)."""
    resources = Path(resources)
    path = table_path(atmosphere_file, resources, ATMOSPHERE_FILE)
    try:
        atmosphere = cached_table(load_atmosphere_table, path)
    except FileNotFoundError:
        raise ModelInputError([_atmosphere_problem(atmosphere_file, path, "not found")]) from None
    except (OSError, UnicodeDecodeError, AtmosphereTableError, TableFileError) as error:
        raise ModelInputError([_atmosphere_problem(atmosphere_file, path, str(error))]) from None
    path = aero_database_path(aero_database, resources)
    try:
        aero = cached_table(load_aero_database, path)
    except FileNotFoundError:
        raise ModelInputError([f"parameter aero_database = {aero_database!r}: file {path} not found"]) from None
    except (OSError, AeroDatabaseError) as error:
        raise ModelInputError([f"parameter aero_database = {aero_database!r}: {error}"]) from None
    return atmosphere, aero


def assemble(values: Mapping, resources: Path) -> tuple[FlightModel, tuple[float, ...]]:
    """Check `values` (defaults filled in), load the tables, build (model, initial state).

    Raises ModelInputError listing every problem, each naming the parameter and value.
    """
    values = with_defaults(values)
    found = parameter_problems(values)
    if found:
        raise ModelInputError(found)
    atmosphere, aero = load_tables(resources, values["aero_database"], values["atmosphere"])
    found = propellant_problems(values, aero)
    if found:
        raise ModelInputError(found)
    model = flight_model(values, atmosphere, aero)
    state = initial_state(values, model.earth)
    outside = domain_problem(state, model.earth)
    if outside:
        raise ModelInputError([f"initial state: {outside}"])
    return model, state


def cached_table(loader, path: Path):
    """loader(path), parsed once per process for each file (identity: resolved path, mtime and
    size); the tables are immutable, so every model and check of the process shares them."""
    stat = path.stat()
    key = (loader.__name__, str(path.resolve()), stat.st_mtime_ns, stat.st_size)
    if key not in _TABLE_CACHE:
        _TABLE_CACHE[key] = loader(path)
    return _TABLE_CACHE[key]
