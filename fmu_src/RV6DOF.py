"""RV6DOF: FMI 2.0 co-simulation slave of the trajmatch six-DOF vehicle model.

Thin on purpose: it registers the interface, checks parameters and calls one
`rv6dof.integrator.advance` per doStep. The physics lives in the `rv6dof`
package packed beside this script under resources/. Interface table: README.md.

Bad input never raises (pythonfmu turns an exception into fmi2Fatal): the
problem is logged with error status, naming the parameter and its value, and
every later doStep returns False (fmi2Discard).
"""

import math
from math import isfinite
from pathlib import Path

from pythonfmu import (Boolean, DefaultExperiment, Fmi2Causality, Fmi2Initial, Fmi2Slave,
                       Fmi2Variability, Real, String)
from pythonfmu.enums import Fmi2Status

from rv6dof.aero_database import AeroDatabaseError, load_aero_database
from rv6dof.atmosphere import AtmosphereTableError, load_atmosphere_table
from rv6dof.domain import domain_problem
from rv6dof.integrator import advance
from rv6dof.model import Environment, FlightModel
from rv6dof.observations import OBSERVATION_NAMES, observe
from rv6dof.vehicle import MassProperties

ATMOSPHERE_FILE = "us1976.csv"
DEFAULT_AERO_FILE = "example_sphere_cone.json"

# (name, default, unit, description). Defaults: the method's full-weight
# vehicle (Table 1) at the example start state (400,000 ft, 7,000 m/s,
# flight-path angle -25 deg, 3 deg angle of attack, spin 1 rev/s).
_V0, _GAMMA0, _ALPHA0 = 7000.0, math.radians(-25.0), math.radians(3.0)
REAL_PARAMETERS = (
    ("m", 149.96, "kg", "vehicle mass"),
    ("x_cm", 0.0, "m", "centre of mass from point o along the axis, positive toward the nose"),
    ("Ixx", 2.56, "kg.m2", "axial moment of inertia"),
    ("I", 22.477, "kg.m2", "transverse moment of inertia about point o"),
    ("reference_station", 0.91, "m", "distance of point o behind the nose"),
    ("X0", 0.0, "m", "initial X of point o, inertial frame (i1 horizontal)"),
    ("Y0", 0.0, "m", "initial Y of point o, inertial frame (i2 horizontal)"),
    ("h0", 121920.0, "m", "initial altitude of point o (h = -Z)"),
    ("psi0", 0.0, "rad", "initial yaw angle of the nonrolling frame"),
    ("theta0", _GAMMA0 + _ALPHA0, "rad", "initial pitch angle of the nonrolling frame"),
    ("u0", _V0 * math.cos(_ALPHA0), "m/s", "initial axial velocity of o, N frame"),
    ("v0", 0.0, "m/s", "initial lateral velocity of o, N frame"),
    ("w0", _V0 * math.sin(_ALPHA0), "m/s", "initial normal velocity of o, N frame"),
    ("p_bar0", 2.0 * math.pi, "rad/s", "initial body roll rate"),
    ("q0", 0.0, "rad/s", "initial pitch rate of the N frame"),
    ("r0", 0.0, "rad/s", "initial yaw rate of the N frame"),
    ("g0", 9.80665, "m/s2", "gravity at sea level"),
    ("density_scale", 1.0, "1", "factor on the US 1976 density (0 = vacuum)"),
    ("C_A_scale", 1.0, "1", "factor on the database's axial force coefficient C_A"),
    ("C_N_scale", 1.0, "1", "factor on the database's normal force coefficient C_N"),
    ("C_m_scale", 1.0, "1", "factor on the database's pitching moment coefficient C_m (about its point)"),
    ("max_step", 0.01, "s", "longest RK4 substep; a communication step is split into equal substeps"),
)
NON_NEGATIVE = ("density_scale", "g0", "reference_station", "C_A_scale", "C_N_scale", "C_m_scale")
STATE_OUTPUTS = (
    ("X", "m", "X of point o, inertial frame"),
    ("Y", "m", "Y of point o, inertial frame"),
    ("Z", "m", "Z of point o, inertial frame (down; altitude = -Z)"),
    ("psi", "rad", "yaw angle of the nonrolling frame"),
    ("theta", "rad", "pitch angle of the nonrolling frame"),
    ("u", "m/s", "axial velocity of o, N frame"),
    ("v", "m/s", "lateral velocity of o, N frame"),
    ("w", "m/s", "normal velocity of o, N frame"),
    ("p_bar", "rad/s", "body roll rate"),
    ("q", "rad/s", "pitch rate of the N frame"),
    ("r", "rad/s", "yaw rate of the N frame"),
)
OBSERVATION_OUTPUTS = (
    ("altitude", "m", "altitude of point o"),
    ("speed", "m/s", "speed of point o"),
    ("alpha_total", "rad", "total angle of attack"),
    ("mach", "1", "Mach number"),
    ("qbar", "Pa", "dynamic pressure"),
    ("knudsen", "1", "Knudsen number on the database's Kn reference length"),
    ("F_Ax", "N", "aerodynamic plus thrust force, n1 component"),
    ("F_Ay", "N", "aerodynamic force, n2 component"),
    ("F_Az", "N", "aerodynamic force, n3 component"),
    ("x_cp", "m", "centre of pressure from o, positive toward the nose"),
    ("static_margin", "1", "(x_cm - x_cp) / vehicle length; > 0 statically stable"),
)
assert tuple(name for name, _, _ in OBSERVATION_OUTPUTS) == OBSERVATION_NAMES
UNITS = {name: unit for name, _, unit, _ in REAL_PARAMETERS}
UNITS.update({name: unit for name, unit, _ in STATE_OUTPUTS + OBSERVATION_OUTPUTS})
UNITS["thrust"] = "N"

_TABLE_CACHE: dict = {}
"""Parsed read-only tables keyed by (path, mtime, size): reset re-runs __init__,
and re-parsing a database per trajectory would cost more than flying it."""


def _cached(loader, path: Path):
    stat = path.stat()
    key = (loader.__name__, str(path.resolve()), stat.st_mtime_ns, stat.st_size)
    if key not in _TABLE_CACHE:
        _TABLE_CACHE[key] = loader(path)
    return _TABLE_CACHE[key]


class RV6DOF(Fmi2Slave):
    author = "trajmatch developers"
    description = ("Six-DOF axisymmetric vehicle in the nonrolling frame: flat Earth, "
                   "US 1976 atmosphere, tabulated aerodynamics, fixed-step RK4")
    version = "0.1.0"
    license = "MIT"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=15.5, step_size=0.01)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._real: list[float] = []
        self._vr: dict[str, int] = {}
        for name, default, _unit, text in REAL_PARAMETERS:
            self._add_real(name, default, text, Fmi2Causality.parameter, Fmi2Variability.fixed)
        self._add_real("thrust", 0.0, "thrust along n1 (N)", Fmi2Causality.input,
                       Fmi2Variability.continuous)
        self._thrust_vr = self._vr["thrust"]
        self._first_output = len(self._real)
        self._first_observation = self._first_output + len(STATE_OUTPUTS)
        self._state_outputs = slice(self._first_output, self._first_observation)
        for name, _unit, text in STATE_OUTPUTS + OBSERVATION_OUTPUTS:
            self._add_real(name, 0.0, text, Fmi2Causality.output, Fmi2Variability.continuous)
        self.inverse_square_gravity = True
        self.register_variable(Boolean(
            "inverse_square_gravity", causality=Fmi2Causality.parameter,
            variability=Fmi2Variability.fixed,
            description="gravity g0 (R_e / (R_e + h))^2 when true, uniform g0 when false"))
        self.aero_database = ""
        self.register_variable(String(
            "aero_database", causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed,
            description="aero database JSON: absolute path, or a file name in the FMU "
                        "resources; empty = the bundled example sphere-cone"))
        self._model: FlightModel | None = None
        self._state: tuple[float, ...] = ()
        self._max_step = 0.01
        self._stopped: str | None = "not initialised"
        self._observations_stale = False
        # The last getReal request and what serving it needs (a master asks the same each step).
        self._request: list[int] | None = None
        self._request_slice: slice | None = None
        self._request_observes = False

    def _add_real(self, name, default, description, causality, variability):
        index = len(self._real)
        self._real.append(float(default))
        self._vr[name] = index
        values = self._real
        initial = Fmi2Initial.exact if causality == Fmi2Causality.output else None
        self.register_variable(Real(
            name, causality=causality, variability=variability, description=description,
            initial=initial,
            getter=lambda: values[index],
            setter=lambda value: values.__setitem__(index, value)))

    def get_real(self, vrs):
        """Fast path: all Real values live in one list indexed by value reference.

        Derived outputs (altitude ... static_margin) are computed only when asked
        for; a request of consecutive value references is served as one slice.
        """
        if vrs != self._request:
            self._remember_request(vrs)
        if self._observations_stale and self._request_observes:
            self._publish_observations()
        if self._request_slice is not None:
            return self._real[self._request_slice]
        values = self._real
        return [values[vr] for vr in vrs]

    def _remember_request(self, vrs) -> None:
        """Note what serving `vrs` needs: the observations or not, and one slice if it can."""
        vrs = list(vrs)
        self._request = vrs
        self._request_observes = max(vrs, default=-1) >= self._first_observation
        first, end = (vrs[0], vrs[0] + len(vrs)) if vrs else (-1, -1)
        consecutive = first >= 0 and vrs == list(range(first, end))
        # A request beyond the Reals takes the list path, whose IndexError names the problem.
        self._request_slice = slice(first, end) if consecutive and end <= len(self._real) else None

    def _value(self, name: str) -> float:
        return self._real[self._vr[name]]

    def _error(self, message: str) -> None:
        self.log(f"{self.instance_name}: {message}", Fmi2Status.error)

    def exit_initialization_mode(self):
        problems = self._parameter_problems()
        model = None
        if not problems:
            model, problems = self._build_model()
        if not problems:
            state = tuple(self._value(name) for name in
                          ("X0", "Y0", "h0", "psi0", "theta0", "u0", "v0", "w0", "p_bar0", "q0", "r0"))
            state = state[:2] + (-state[2],) + state[3:]
            outside = domain_problem(state)
            if outside:
                problems.append(f"initial state: {outside}")
        if problems:
            for problem in problems:
                self._error(problem)
            self._stopped = "; ".join(problems)
            return
        self._model, self._state, self._stopped = model, state, None
        self._max_step = self._value("max_step")
        self._publish()

    def _parameter_problems(self) -> list[str]:
        """Every invalid parameter, each naming the parameter and its value."""
        problems = [f"parameter {name} = {self._value(name)!r} is not finite"
                    for name, *_ in REAL_PARAMETERS if not math.isfinite(self._value(name))]
        if problems:
            return problems
        mass = MassProperties(self._value("m"), self._value("x_cm"), self._value("Ixx"), self._value("I"))
        problems += [f"parameter {text}" for text in mass.problems()]
        if self._value("max_step") <= 0.0:
            problems.append(f"parameter max_step = {self._value('max_step')!r} must be > 0.0")
        for name in NON_NEGATIVE:
            if self._value(name) < 0.0:
                problems.append(f"parameter {name} = {self._value(name)!r} must be >= 0")
        return problems

    def _build_model(self) -> tuple[FlightModel | None, list[str]]:
        resources = Path(self.resources or ".")
        name = str(self.aero_database or "").strip() or DEFAULT_AERO_FILE
        aero_path = Path(name) if Path(name).is_absolute() else resources / name
        try:
            atmosphere = _cached(load_atmosphere_table, resources / ATMOSPHERE_FILE)
        except (OSError, AtmosphereTableError) as error:
            return None, [f"atmosphere table {resources / ATMOSPHERE_FILE}: {error}"]
        try:
            aero = _cached(load_aero_database, aero_path)
        except FileNotFoundError:
            return None, [f"parameter aero_database = {self.aero_database!r}: file {aero_path} not found"]
        except (OSError, AeroDatabaseError) as error:
            return None, [f"parameter aero_database = {self.aero_database!r}: {error}"]
        environment = Environment(atmosphere, density_scale=self._value("density_scale"),
                                  g0=self._value("g0"),
                                  inverse_square_gravity=bool(self.inverse_square_gravity))
        mass = MassProperties(self._value("m"), self._value("x_cm"), self._value("Ixx"), self._value("I"))
        scales = (self._value("C_A_scale"), self._value("C_N_scale"), self._value("C_m_scale"))
        return FlightModel(mass, aero, environment, self._value("reference_station"), scales), []

    def _publish(self) -> None:
        self._real[self._state_outputs] = self._state
        self._observations_stale = True

    def _publish_observations(self) -> None:
        thrust = self._real[self._thrust_vr]
        observations = observe(self._state, self._model, thrust)
        start = self._first_observation
        self._real[start:start + len(observations)] = observations
        self._observations_stale = False

    def do_step(self, current_time, step_size):
        if self._stopped is not None:
            self._error(f"refusing to step at t = {current_time!r} s: {self._stopped}")
            return False
        thrust = self._real[self._thrust_vr]
        if not isfinite(thrust):
            self._stopped = f"input thrust = {thrust!r} is not finite"
            self._error(self._stopped)
            return False
        state, problem = advance(self._state, step_size, self._max_step, self._model, thrust)
        self._state = state
        if problem:
            self._stopped = f"stopped at t = {current_time!r} s: {problem}"
            self._error(self._stopped)
            return False
        self._publish()
        return True
