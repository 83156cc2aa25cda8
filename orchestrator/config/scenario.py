"""Scenario files: YAML parsed once into frozen dataclasses (models/scenarios/*.yaml).

A scenario composes vehicle files (models/vehicles/*.yaml) as components of one
FMU, gives them a common initial state and environment, and states the
experiment, the objective and the optimisation. Every problem in a file is
reported at once with its key path and value; nothing is evaluated as code;
relative paths resolve against the file's folder. Units: SI, except where a
key's name says otherwise (altitude_ft, *_deg).
"""

import dataclasses
import hashlib
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

from rv6dof.frames import STATE_NAMES
from rv6dof.initial_state import initial_state

from ..errors import SHOWN_CHARACTERS, InputError, shown
from ..io.input_file import resolved_or_refused
from ..limits import MAX_CONSTRAINTS, MAX_ITERATIONS, flag, option_problems, steps_problem
from ..paths import COMPONENT_FMUS, DEFAULT_FMU_KIND, fmu_path
from .body import parse_body
from .connections import connection_problems, fmu_variables, parse_connections
from .design import SEPARATOR, design_name_problem, free_name, is_shared, split_free
from .experiments import FileReference, MatchExperiment, flight_problems, parse_file_reference, parse_weight
from .flight_design import FlightDesign, parse_flight_design
from .fmu_parameters import bound_problems, fmu_parameter_problems, shared_parameter_problem
from .frozen import FrozenDict
from .parameters import DESIGN_PARAMETERS, FREE_PARAMETERS, FT, mass_property_problems
from .reader import MISSING, Reader, _yaml11_float, load_yaml
from .robustness import Robustness, parse_robustness
from .weighting import OBJECTIVE_KEYS, Weighting, parse_weighting


@dataclass(frozen=True)
class Component:
    """One FMU instance: a vehicle file (flown by the scenario's vehicle FMU) or, with `fmu`
    set, another FMU (e.g. the thrust law), and its parameter values."""

    name: str
    vehicle_file: Path | None
    vehicle_name: str
    parameters: dict = field(hash=False)
    fmu: Path | None = None
    origins: dict = field(default_factory=dict, hash=False, compare=False)
    """parameter name -> the key path its value was given at (for messages)."""

    @property
    def is_vehicle(self) -> bool:
        return self.fmu is None


@dataclass(frozen=True)
class InitialState:
    """Common start state (SI: m, m/s, rad, rad/s).

    On a round Earth the altitude is geodetic, speed and flight-path angle are
    relative to the Earth, psi is the heading from north, and latitude and
    longitude (geodetic, rad) place the start point.
    """

    altitude_m: float
    speed: float
    flight_path_angle: float
    angle_of_attack: float
    psi: float
    p_bar: float
    q: float
    r: float
    latitude: float = 0.0
    longitude: float = 0.0

    def fmu_parameters(self) -> dict:
        state = initial_state(altitude_m=self.altitude_m, speed=self.speed,
                              flight_path_angle=self.flight_path_angle,
                              angle_of_attack=self.angle_of_attack, psi=self.psi,
                              p_bar=self.p_bar, q=self.q, r=self.r)
        names = ("X0", "Y0", "h0", "psi0", "theta0", "u0", "v0", "w0", "p_bar0", "q0", "r0")
        values = dict(zip(names, state, strict=True))
        values["h0"] = self.altitude_m
        values.update(latitude0=self.latitude, longitude0=self.longitude)
        return values


@dataclass(frozen=True)
class Experiment:
    step: float
    max_step: float
    stop_component: str
    stop_altitude_m: float
    max_time: float


@dataclass(frozen=True)
class Objective:
    reference: str
    candidate: str
    weights: tuple[float, ...]      # in rv6dof.frames.STATE_NAMES order
    epsilon_tolerance: float
    weighting: Weighting = Weighting()  # normalise, cost, noise (orchestrator.config.weighting)


@dataclass(frozen=True)
class LinearConstraint:
    """lower <= sum(coefficients[p] * p) <= upper (either side may be None)."""

    name: str
    coefficients: dict = field(hash=False)
    lower: float | None
    upper: float | None


@dataclass(frozen=True)
class Optimization:
    free: tuple[str, ...]
    bounds: Mapping = field(hash=False)         # name -> (lower, upper); read-only (FrozenDict)
    constraints: tuple[LinearConstraint, ...]
    method: str
    start: str | dict
    max_iterations: int
    ftol: float
    finite_difference_step: float
    penalty: float
    workers: int
    static_margin_min: float | None = None   # at the bottom of the window; None: no constraint
    flat_fallback: bool = True      # a flat parameter takes its similarity rule's value (docs/method.md)
    defaults: dict = field(default_factory=dict, hash=False)  # FMU start values of free non-vehicle parameters
    jacobian: str = "forward"       # the residual Jacobian: forward (n + 1 flights) or central (2 n + 1)
    optimality_tolerance: float = 1e-6   # "converged": omega <= this, or the gain left negligible (matching.optimality)
    chi_square_cost: bool = False   # every reference a file with stated sigma: the cost is a chi-square
    sequential: bool | None = None  # several experiments fitted one at a time first (None: with box_centre;
                                    # orchestrator.studies.sequential)
    intervals: str = "auto"         # each parameter's 95 % interval: linear, profile, or auto (studies.intervals)


@dataclass(frozen=True)
class Scenario:
    source: Path
    sha256: str
    name: str
    fmu: Path
    components: dict = field(hash=False)        # name -> Component
    initial_state: InitialState = None      # type: ignore[assignment]  # each set by load_scenario
    environment: dict = field(default_factory=dict, hash=False)
    experiment: Experiment = None           # type: ignore[assignment]
    objective: Objective = None             # type: ignore[assignment]
    optimization: Optimization = None       # type: ignore[assignment]
    min_static_margin: float = 0.0
    robustness: Robustness | None = None      # the robustness: section (dispersions, samples)
    connections: tuple = ()                   # Connection objects (orchestrator.config.connections)
    experiments: tuple = ()                   # MatchExperiment objects (orchestrator.config.experiments)
    inputs: tuple = ()                        # every file it reads (--force never replaces a folder holding one)
    flight_design: FlightDesign | None = None  # candidate flights to rank (orchestrator.config.flight_design)

    SINGLE = "experiment"
    """The name of the one experiment of a scenario without experiments: (as_experiments)."""

    def as_experiments(self) -> "Scenario":
        """The scenario as a list of experiments: itself when it has experiments:, else its one
        experiment named SINGLE (its start, environment and reference component, weight 1)."""
        if self.experiments:
            return self
        one = MatchExperiment(self.SINGLE, self.initial_state, dict(self.environment), self.objective.reference, 1.0)
        return dataclasses.replace(self, experiments=(one,),
                                   objective=dataclasses.replace(self.objective, reference=""),
                                   experiment=dataclasses.replace(self.experiment, stop_component=""))

    def experiment_named(self, name: str) -> MatchExperiment:
        return next(e for e in self.experiments if e.name == name)

    def for_experiment(self, name: str) -> "Scenario":
        """The single-experiment scenario of one experiment with a component reference: its
        start, environment and reference, no experiments: (designs given to it are per-experiment
        resolved: experiment_design)."""
        e = self.experiment_named(name)
        assert isinstance(e.reference, str)
        return dataclasses.replace(
            self, initial_state=e.initial_state, environment=dict(e.environment), experiments=(),
            objective=dataclasses.replace(self.objective, reference=e.reference),
            experiment=dataclasses.replace(self.experiment, stop_component=e.reference))

    def fmu_design(self, design: dict, name: str) -> dict:
        """experiment_design without the experiment's sensor error terms: what its candidate FMU is set to."""
        values = self.experiment_design(design, name)
        reference = self.experiment_named(name).reference
        if isinstance(reference, FileReference):
            values = {k: v for k, v in values.items() if reference.sensor.term(k) is None}
        return values

    def experiment_design(self, design: dict, name: str) -> dict:
        """The FMU values of a design for one experiment: shared parameters as they are,
        per-experiment ones (p@name) as p; other experiments' dropped."""
        values = {k: v for k, v in design.items() if is_shared(k)}
        values.update({base: v for k, v in design.items() for base, experiment in [split_free(k)]
                       if experiment == name})
        return values

    def fmu_parameters(self, component: str, design: dict | None = None) -> dict:
        """Every FMU parameter of a component, with design values overriding its own.

        A component given by `fmu:` gets its own parameters only (no initial state)."""
        values = dict(self.components[component].parameters)
        if not self.components[component].is_vehicle:
            values.update(design or {})
            return values
        values.update(self.initial_state.fmu_parameters())
        values.update(self.environment)
        values["max_step"] = self.experiment.max_step
        values.update(design or {})         # a free parameter may be an initial-state or environment one
        return values

    def free_value(self, name: str) -> float:
        """A free parameter's own value for the candidate: its component's, else the FMU's start
        (p@experiment: the value in that experiment's start and environment)."""
        base, experiment = split_free(name)
        scenario = self
        if experiment:
            e = self.experiment_named(experiment)
            term = e.reference.sensor.term(base) if isinstance(e.reference, FileReference) else None
            if term is not None:                                           # a sensor error term
                return term.start
            scenario = dataclasses.replace(self, initial_state=e.initial_state, environment=dict(e.environment))
        parameters = scenario.fmu_parameters(self.objective.candidate)
        return float(parameters[base] if base in parameters else self.optimization.defaults[base])

    def robustness_section(self) -> Robustness:
        """The robustness: section; InputError when the file has none, or, with experiments:, when
        it disperses a design parameter that is free per experiment (a sample disperses one
        vehicle: orchestrator.matching.experiments.experiment_case)."""
        if self.robustness is None:
            raise InputError(self.source.name, ["robustness: missing"])
        per_experiment = {split_free(k)[0] for k in self.optimization.free if not is_shared(k)}
        problems = [f"robustness.dispersions.{d.key}: {d.sets} is free per experiment "
                    "(optimization.per_experiment); a design dispersion moves the one vehicle every "
                    "experiment flies" for d in self.robustness.dispersions
                    if d.kind == "design" and d.sets in per_experiment]
        if problems:
            raise InputError(self.source.name, problems)
        return self.robustness

    def design(self, component: str) -> dict:
        """A component's own design values (m, x_cm, Ixx, I; SI)."""
        parameters = self.fmu_parameters(component)
        return {k: float(parameters[k]) for k in DESIGN_PARAMETERS}

    @property
    def candidate(self) -> Component:
        return self.components[self.objective.candidate]

    @property
    def reference(self) -> Component:
        return self.components[self.objective.reference]


NAMED_STARTS = ("similarity", "box_centre")
"""The named starts of optimization.start and --start (besides a start design)."""
SIMILARITY_FROM_FILE = ("similarity needs the reference's mass properties, unknown for a file reference: "
                        "give a start design or box_centre")
"""Why the similarity start cannot start a fit with a file reference."""


def start_problem(start, experiments) -> str | None:
    """Why `start` (a named start or a start design) cannot start the optimisation of
    `experiments` (empty: a single-experiment scenario), or None: the one rule of the
    scenario's optimization.start, --start and the API's start=."""
    if start == "similarity" and any(e.from_file for e in experiments):
        return SIMILARITY_FROM_FILE
    return None


def load_scenario(path) -> Scenario:
    """Parse and check a scenario file and the vehicle files it references."""
    path = resolved_or_refused(path)
    data = load_yaml(path)
    read = Reader(path)
    base = path.parent
    read.unknown(data, {"scenario", "components", "connections", "initial_state", "environment",
                        "experiment", "objective", "similarity", "optimization", "robustness",
                        "experiments", "flight_design"}, "")
    head = read.section(data, "scenario", "scenario")
    read.unknown(head, {"name", "fmu", "description"}, "scenario")
    fmu = fmu_path(read.string(head, "fmu", "scenario.fmu", DEFAULT_FMU_KIND), base)
    components = _components(read, read.section(data, "components", "components"), base)
    environment_section = read.section(data, "environment", "environment", required=False)
    environment = _environment(read, environment_section, base)
    state_section = read.section(data, "initial_state", "initial_state")
    state = _initial_state(read, state_section, environment["earth"])
    several = data.get("experiments") is not None
    experiment = _experiment(read, read.section(data, "experiment", "experiment"), components, several)
    objective = _objective(read, read.section(data, "objective", "objective"), components, several)
    similarity = read.section(data, "similarity", "similarity", required=False)
    read.unknown(similarity, {"min_static_margin"}, "similarity")
    margin = read.number(similarity, "min_static_margin", "similarity.min_static_margin", 0.0)
    experiments = _experiments(read, data.get("experiments"), components, base, fmu,
                               state_section, environment_section) if several else ()
    optimization = _optimization(read, read.section(data, "optimization", "optimization"), fmu,
                                 tuple(e.name for e in experiments))
    optimization = with_sensor_terms(optimization, experiments)
    if experiments and all(e.from_file for e in experiments):
        optimization = dataclasses.replace(optimization, chi_square_cost=True)
    problem = start_problem(optimization.start, experiments)
    if problem:
        read.problem("optimization.start", problem)
    if any(e.from_file for e in experiments) and not objective.weighting.is_raw:
        read.problem("objective", "normalise and output_error apply to component references; a file "
                     "reference is weighted by its channels' sigma")
    elif experiments and not objective.weighting.is_raw:
        # the fit over experiments weights each by the method's J (and objective.noise for its bounds)
        read.problem("objective", f"normalise {shown(objective.weighting.normalise)} and cost "
                     f"{shown(objective.weighting.cost)}: a scenario with experiments: is fitted with the method's "
                     "raw weights (normalise: none, cost: weighted); state objective.noise for its bounds")
    robustness = parse_robustness(read, data)

    def conditions(where: str, state_over: dict, environment_over: dict) -> tuple:
        inner = _ExperimentReader(read, where, {"initial_state": state_over, "environment": environment_over})
        environment = _environment(inner, {**environment_section, **environment_over}, base)
        return _initial_state(inner, {**state_section, **state_over}, environment["earth"]), environment

    flight_design = parse_flight_design(read, data.get("flight_design"), experiments, optimization.free, conditions)
    for flight in flight_design.flights if flight_design else ():
        if experiment.stop_altitude_m >= flight.initial_state.altitude_m:
            read.problem(f"flight_design: {flight.name}",
                         f"starts at altitude_ft {flight.initial_state.altitude_m / FT:.6g}, not above "
                         f"experiment.stop.altitude_below_ft ({experiment.stop_altitude_m / FT:.6g})")
    connections = parse_connections(read, data.get("connections"))
    _check_connections(read, connections, components, fmu, objective.reference)
    name = read.string(head, "name", "scenario.name", path.stem)
    for where, reason in flight_problems(experiment, state, experiments):
        read.problem(where, reason)
    read.raise_if_any()
    scenario = Scenario(source=path, sha256=hashlib.sha256(path.read_bytes()).hexdigest(),
                        name=name, fmu=fmu,
                        components=components, initial_state=state, environment=environment,
                        experiment=experiment, objective=objective, optimization=optimization,
                        min_static_margin=margin, robustness=robustness, connections=connections,
                        experiments=experiments, inputs=tuple(dict.fromkeys([*read.files, fmu])),
                        flight_design=flight_design)
    for where, reason in fmu_parameter_problems(scenario):   # the FMUs' own rules
        read.problem(where, reason)
    read.raise_if_any()
    return scenario


def _experiments(read: Reader, entries, components: dict, base: Path, fmu: Path, state_section: dict,
                 environment_section: dict) -> tuple[MatchExperiment, ...]:
    """The experiments: list; each start and environment over the top-level ones."""
    if not isinstance(entries, list) or not entries:
        read.problem("experiments", f"{shown(entries)} must be a non-empty list of experiments")
        return ()
    variables = fmu_variables(fmu)
    found: list[MatchExperiment] = []
    for _, where, spec in read.mappings(entries, "experiments",
                                        {"name", "initial_state", "environment", "reference", "weight"}):
        name = read.string(spec, "name", f"{where}.name")
        if not name or SEPARATOR in name or name in {e.name for e in found}:
            read.problem(f"{where}.name", f"{shown(name)} must be a unique name without '{SEPARATOR}'")
        state_over = read.section(spec, "initial_state", f"{where}.initial_state", required=False)
        environment_over = read.section(spec, "environment", f"{where}.environment", required=False)
        inner = _ExperimentReader(read, where, {"initial_state": state_over, "environment": environment_over})
        environment = _environment(inner, {**environment_section, **environment_over}, base)
        state = _initial_state(inner, {**state_section, **state_over}, environment["earth"])
        reference = spec.get("reference")
        if isinstance(reference, dict):
            reference = parse_file_reference(read, reference, f"{where}.reference", base, variables)
        elif not (isinstance(reference, str) and reference in components and components[reference].is_vehicle):
            read.problem(f"{where}.reference", f"{shown(reference)} must be a vehicle component "
                         f"({', '.join(n for n, c in components.items() if c.is_vehicle)}) or a file: mapping")
            reference = None
        weight = parse_weight(read, spec, where)
        if reference is not None:
            found.append(MatchExperiment(name, state, environment, reference, weight))
    return tuple(found)


class _ExperimentReader(Reader):
    """The reader of one experiment's initial_state and environment (the top-level sections with
    the experiment's keys over them): a problem is reported at its full key path
    (experiments[i].initial_state.key), but for an inherited key's that the top-level section
    reported already. Its problems and files are the scenario reader's."""

    def __init__(self, read: Reader, where: str, given: dict):
        super().__init__(read.source)
        self.problems, self.files = read.problems, read.files
        self._where, self._given, self._reported = where, given, set(read.problems)

    def problem(self, path: str, text: str) -> None:
        section, _, rest = path.partition(".")
        inherited = rest.split(".", 1)[0] not in self._given.get(section, {})
        if not (inherited and f"{path}: {text}" in self._reported):
            super().problem(f"{self._where}.{path}", text)


def _check_connections(read: Reader, connections, components: dict, vehicle_fmu: Path,
                       reference: str) -> None:
    """Every connection against the components' FMUs (orchestrator.config.connections)."""
    if not connections:
        return
    variables = {name: fmu_variables(vehicle_fmu if c.is_vehicle else c.fmu)
                 for name, c in components.items()}
    if variables and any(v is None for n, v in variables.items() if components[n].is_vehicle):
        read.problem("scenario.fmu", f"{vehicle_fmu}: not a readable FMU (needed by connections:)")
    algebraic = {name for name, c in components.items() if not c.is_vehicle}
    for i, reason in connection_problems(connections, variables, reference, algebraic):
        read.problem(f"connections[{i}]", f"{connections[i]}: {reason}")


def _vehicle(read: Reader, path: Path, where: str) -> tuple[str, dict]:
    try:
        data = load_yaml(path)
    except InputError as error:
        read.problem(where, f"{path.name}: {'; '.join(error.problems)}")
        return "", {}
    inner = Reader(path)
    inner.unknown(data, {"vehicle"}, "")
    vehicle = inner.section(data, "vehicle", "vehicle")
    inner.unknown(vehicle, {"name", "description", "parameters"}, "vehicle")
    parameters = inner.section(vehicle, "parameters", "vehicle.parameters")
    values = _vehicle_parameters(inner, parameters, "vehicle.parameters", path.parent)
    for name in DESIGN_PARAMETERS:
        if name not in parameters:
            inner.problem(f"vehicle.parameters.{name}", "missing")
    name = inner.string(vehicle, "name", "vehicle.name", path.stem)
    for problem in inner.problems:
        read.problem(where, f"{path.name}: {problem}")
    read.files += inner.files
    return name, values


def _vehicle_parameters(read: Reader, parameters: dict, where: str, base: Path) -> dict:
    """A vehicle's parameters (vehicle.parameters, components.<name>.parameters): aero_database,
    a path from the file's folder, and any Real parameter a design may hold (design_name_problem)
    but those the scenario sets for every vehicle after them (shared_parameter_problem); the
    values by the design rules (mass_property_problems: the FMU's limits, the mass properties)."""
    values: dict = {}
    for key in parameters:
        name = key if isinstance(key, str) and len(key) <= SHOWN_CHARACTERS else shown(key)
        if not isinstance(key, str):
            read.problem(f"{where}.{name}", "must be a parameter's name (a string)")
        elif key == "aero_database":
            values[key] = str(read.path(parameters, key, f"{where}.{key}", base))
        elif problem := shared_parameter_problem(key) or design_name_problem(key):
            read.problem(f"{where}.{name}", problem)
        else:
            values[key] = read.number(parameters, key, f"{where}.{key}")
    for name, reason in mass_property_problems({k: v for k, v in values.items() if v == v}):
        read.problem(f"{where}.{name}", reason)
    return values


def _components(read: Reader, section: dict, base: Path) -> dict:
    components = {}
    for name, spec in section.items():
        where = f"components.{name}"
        if not isinstance(spec, dict):
            read.problem(where, f"{shown(spec)} must be a mapping with a 'vehicle' file")
            continue
        if "fmu" in spec:
            components[name] = _fmu_component(read, name, spec, base)
            continue
        read.unknown(spec, {"vehicle", "parameters"}, where)
        vehicle_file = read.path(spec, "vehicle", f"{where}.vehicle", base)
        vehicle_name: str = ""
        parameters: dict = {}
        if vehicle_file.is_file():
            vehicle_name, parameters = _vehicle(read, vehicle_file, f"{where}.vehicle")
        overrides = read.section(spec, "parameters", f"{where}.parameters", required=False)
        origins = {k: f"{where}.vehicle: {vehicle_file.name}: vehicle.parameters.{k}" for k in parameters}
        origins.update({k: f"{where}.parameters.{k}" for k in overrides})
        parameters = {**parameters,
                      **_vehicle_parameters(read, overrides, f"{where}.parameters", base)}
        components[name] = Component(name, vehicle_file, vehicle_name, parameters, origins=origins)
    if not section:
        read.problem("components", "needs at least a reference and a candidate component")
    return components


def _fmu_component(read: Reader, name: str, spec: dict, base: Path) -> Component:
    """A component given by `fmu:` (thrust_law or a path) and its parameters (numbers, strings,
    booleans; checked against the FMU's parameters)."""
    where = f"components.{name}"
    read.unknown(spec, {"fmu", "parameters"}, where)
    text = read.string(spec, "fmu", f"{where}.fmu")
    path = COMPONENT_FMUS.get(text) or resolved_or_refused(base / text, f"{read.source.name}: {where}.fmu")
    read.files.append(path)
    variables = fmu_variables(path)
    if variables is None:
        read.problem(f"{where}.fmu", f"{shown(text)}: not a readable FMU ({path}; "
                     f"thrust_law names {COMPONENT_FMUS['thrust_law']}, build it with `trajmatch build`)")
    parameters = read.section(spec, "parameters", f"{where}.parameters", required=False)
    values = {}
    for key, value in parameters.items():
        known = variables.get(key) if variables else None
        if variables is not None and (known is None or known.causality != "parameter"):
            read.problem(f"{where}.parameters.{key}", f"the FMU {path.name} has no parameter {key!r}")
        elif isinstance(value, (bool, str)):
            values[key] = value
        else:
            values[key] = read.number(parameters, key, f"{where}.parameters.{key}")
    return Component(name, None, text, values, path,
                     origins={k: f"{where}.parameters.{k}" for k in values})


ROUND_EARTH_KEYS = ("latitude_deg", "longitude_deg", "heading_deg")
"""Initial-state keys that only a round Earth gives a meaning."""


def _initial_state(read: Reader, s: dict, earth: str) -> InitialState:
    keys = {"altitude_ft": "ft", "speed_m_s": "", "flight_path_angle_deg": "deg",
            "angle_of_attack_deg": "deg", "psi_deg": "deg", "p_bar_rad_s": "",
            "q_rad_s": "", "r_rad_s": "", **dict.fromkeys(ROUND_EARTH_KEYS, "deg")}
    read.unknown(s, keys, "initial_state")
    deg = math.radians
    given = [key for key in ROUND_EARTH_KEYS if isinstance(s, dict) and key in s]
    if earth == "flat":
        for key in given:
            read.problem(f"initial_state.{key}", "needs a round Earth (environment.body: spherical, "
                                                 "wgs84 or another body); the flat Earth has no latitude, "
                                                 "longitude or heading")
    if isinstance(s, dict) and "heading_deg" in s and "psi_deg" in s:
        read.problem("initial_state.heading_deg", "give heading_deg or psi_deg, not both (the same angle)")
    heading_key = "heading_deg" if isinstance(s, dict) and "heading_deg" in s else "psi_deg"
    return InitialState(
        altitude_m=read.number(s, "altitude_ft", "initial_state.altitude_ft", gt=0) * FT,
        speed=read.number(s, "speed_m_s", "initial_state.speed_m_s", gt=0),
        flight_path_angle=deg(read.number(s, "flight_path_angle_deg",
                                          "initial_state.flight_path_angle_deg", gt=-90, lt=90)),
        angle_of_attack=deg(read.number(s, "angle_of_attack_deg", "initial_state.angle_of_attack_deg",
                                        0.0, gt=-90, lt=90)),
        psi=deg(read.number(s, heading_key, f"initial_state.{heading_key}", 0.0)),
        p_bar=read.number(s, "p_bar_rad_s", "initial_state.p_bar_rad_s", 0.0),
        q=read.number(s, "q_rad_s", "initial_state.q_rad_s", 0.0),
        r=read.number(s, "r_rad_s", "initial_state.r_rad_s", 0.0),
        latitude=deg(read.number(s, "latitude_deg", "initial_state.latitude_deg", 0.0, ge=-90, le=90)),
        longitude=deg(read.number(s, "longitude_deg", "initial_state.longitude_deg", 0.0,
                                  ge=-360, le=360)))


def _environment(read: Reader, s: dict, base: Path) -> dict:
    read.unknown(s, {"density_scale", "inverse_square_gravity", "g0", "earth", "body", "atmosphere"},
                 "environment")
    atmosphere = {"atmosphere": str(read.path(s, "atmosphere", "environment.atmosphere", base))} \
        if "atmosphere" in s else {}
    return {**parse_body(read, s), **atmosphere,
            "density_scale": read.number(s, "density_scale", "environment.density_scale", 1.0, ge=0),
            "inverse_square_gravity": read.boolean(s, "inverse_square_gravity",
                                                   "environment.inverse_square_gravity", True),
            "g0": read.number(s, "g0", "environment.g0", 9.80665, ge=0)}


def _experiment(read: Reader, s: dict, components: dict, several: bool = False) -> Experiment:
    """experiment: the grid and the stop (with experiments:, the stop applies to each component
    reference and names no component)."""
    read.unknown(s, {"step_s", "max_step_s", "stop", "max_time_s"}, "experiment")
    step = read.number(s, "step_s", "experiment.step_s", gt=0)
    stop = read.section(s, "stop", "experiment.stop")
    read.unknown(stop, {"component", "altitude_below_ft"}, "experiment.stop")
    component = read.string(stop, "component", "experiment.stop.component", "" if several else MISSING)
    if components and component and component not in components:
        read.problem("experiment.stop.component", f"{shown(component)} is not a component "
                     f"(components: {', '.join(components)})")
    experiment = Experiment(step=step,
                            max_step=read.number(s, "max_step_s", "experiment.max_step_s", step, gt=0),
                            stop_component=component,
                            stop_altitude_m=read.number(stop, "altitude_below_ft",
                                                        "experiment.stop.altitude_below_ft", ge=0) * FT,
                            max_time=read.number(s, "max_time_s", "experiment.max_time_s", 600.0, gt=0))
    too_many = steps_problem(experiment.step, experiment.max_time)
    if too_many:
        read.problem("experiment.step_s", too_many)
    return experiment


def _objective(read: Reader, s: dict, components: dict, several: bool = False) -> Objective:
    read.unknown(s, {"reference", "candidate", "weights", "epsilon_tolerance"} | OBJECTIVE_KEYS, "objective")
    names = []
    for role in ("reference", "candidate"):
        optional = several and role == "reference"      # with experiments:, each names its reference
        name = read.string(s, role, f"objective.{role}", "" if optional else MISSING)
        if components and name and name not in components:
            read.problem(f"objective.{role}", f"{shown(name)} is not a component "
                         f"(components: {', '.join(components)})")
        names.append(name)
    if names[0] and names[0] == names[1]:
        read.problem("objective.candidate", f"{shown(names[1])} is also the reference")
    weights = read.section(s, "weights", "objective.weights")
    read.unknown(weights, STATE_NAMES, "objective.weights")
    values = tuple(read.number(weights, name, f"objective.weights.{name}", 0.0, ge=0)
                   for name in STATE_NAMES)
    if weights and not any(v > 0 for v in values if not math.isnan(v)):
        read.problem("objective.weights", "at least one weight must be > 0")
    return Objective(names[0], names[1], values,
                     read.number(s, "epsilon_tolerance", "objective.epsilon_tolerance", 0.05, gt=0),
                     parse_weighting(read, s))


def _free_parameters(read: Reader, free, fmu: Path) -> tuple[list, dict]:
    """optimization.free: the vehicle's named parameters, or any Real parameter of the FMU
    (its modelDescription: causality parameter, type Real). Returns (names, FMU start values
    of the non-vehicle ones)."""
    if not isinstance(free, list) or not free or not all(isinstance(p, str) for p in free):
        read.problem("optimization.free", f"{shown(free)} must be a non-empty list of parameter names")
        return [], {}
    free = _once(read, free, "optimization.free")
    extra = [p for p in free if p not in FREE_PARAMETERS]
    if not extra:
        return free, {}
    variables = fmu_variables(fmu)
    if variables is None:
        read.problem("optimization.free", f"{', '.join(extra)}: cannot be checked: {fmu} is not a readable FMU")
        return free, {}
    defaults = {}
    for name in extra:
        variable = variables.get(name)
        if variable is None:
            read.problem(f"optimization.free.{name}", f"the FMU {fmu.name} has no variable {name!r}")
        elif variable.causality != "parameter" or variable.type != "Real":
            read.problem(f"optimization.free.{name}", f"must be a Real parameter of the FMU {fmu.name}; "
                         f"it is a {variable.type} with causality {variable.causality}")
        else:
            defaults[name] = float(variable.start) if variable.start not in (None, "") else 0.0
    return free, defaults


def _once(read: Reader, names: list, where: str) -> list:
    """The names of a list, each once; a name given twice is a problem at its second place (it
    would be one parameter in two places of the solver's vector)."""
    first: dict = {}
    for i, name in enumerate(names):
        if name in first:
            read.problem(f"{where}[{i}]", f"{shown(name)} given twice (also {where}[{first[name]}]); "
                         "list each parameter once")
        first.setdefault(name, i)
    return list(first)


def _per_experiment(read: Reader, s: dict, free: list, bounds_section: dict, experiments: tuple) -> list:
    """optimization.per_experiment: free parameters with one value per experiment (p@name each,
    sharing p's bounds); the rest are shared by every experiment."""
    names = s.get("per_experiment") or []
    if names and not experiments:
        read.problem("optimization.per_experiment", "needs experiments:")
        return free
    if not isinstance(names, list) or any(n not in free for n in names):
        read.problem("optimization.per_experiment", f"{shown(names)} must list free parameters")
        return free
    names = _once(read, names, "optimization.per_experiment")
    expanded = []
    for p in free:
        expanded += [free_name(p, e) for e in experiments] if p in names else [p]
    for p in names:
        if p in bounds_section:
            bounds_section.update({free_name(p, e): bounds_section[p] for e in experiments})
    return expanded


def _optimization(read: Reader, s: dict, fmu: Path, experiments: tuple = ()) -> Optimization:
    read.unknown(s, {"free", "bounds", "constraints", "method", "start", "max_iterations", "ftol", "per_experiment",
                     "finite_difference_step", "penalty", "workers", "static_margin_min", "flat_fallback",
                     "jacobian", "optimality_tolerance", "sequential", "intervals"},
                "optimization")
    free, defaults = _free_parameters(read, s.get("free", list(DESIGN_PARAMETERS)), fmu)
    bounds = {}
    section = dict(read.section(s, "bounds", "optimization.bounds"))
    read.unknown(section, set(FREE_PARAMETERS) | set(free), "optimization.bounds")
    free = _per_experiment(read, s, free, section, experiments)
    for name in free:
        pair = section.get(name)
        pair = [_yaml11_float(v) for v in pair] if isinstance(pair, list) else pair  # 1e300 as read.number reads it
        where = f"optimization.bounds.{name}"
        if (not isinstance(pair, list) or len(pair) != 2
                or not all(isinstance(v, (int, float)) and not isinstance(v, bool)
                           and math.isfinite(v) for v in pair)):
            read.problem(where, f"{shown(pair)} must be [lower, upper]")
            continue
        if pair[0] >= pair[1]:
            read.problem(where, f"lower {shown(pair[0])} >= upper {shown(pair[1])}")
            continue
        bounds[name] = (float(pair[0]), float(pair[1]))
        base_name = split_free(name)[0]          # p@experiment has p's bounds: reported once, at p
        for reason in bound_problems(base_name, bounds[name]):
            if f"optimization.bounds.{base_name}: {reason}" not in read.problems:
                read.problem(f"optimization.bounds.{base_name}", reason)
    constraints = []
    specs = s.get("constraints", []) or []
    if isinstance(specs, list) and len(specs) > MAX_CONSTRAINTS:
        read.problem("optimization.constraints", f"{len(specs):,} constraints, more than the limit of "
                     f"{MAX_CONSTRAINTS:,}")
        specs = []
    for i, where, spec in read.mappings(specs, "optimization.constraints", {"name", "linear", "lower", "upper"}):
        linear = read.section(spec, "linear", f"{where}.linear")
        for key in linear:
            if key not in free:
                read.problem(f"{where}.linear.{key}", "is not a free parameter")
        coefficients = {k: read.number(linear, k, f"{where}.linear.{k}") for k in linear}
        lower = read.number(spec, "lower", f"{where}.lower", None)
        upper = read.number(spec, "upper", f"{where}.upper", None)
        if lower is None and upper is None:
            read.problem(where, "needs lower, upper or both")
        constraints.append(LinearConstraint(read.string(spec, "name", f"{where}.name", f"c{i}"),
                                            coefficients, lower, upper))
    start = _start(read, s.get("start", "similarity"), free, bounds)
    return Optimization(
        free=tuple(free), bounds=FrozenDict(bounds), constraints=tuple(constraints),
        method=read.string(s, "method", "optimization.method", "SLSQP", choices=("SLSQP", "least_squares")),
        start=start,
        max_iterations=read.integer(s, "max_iterations", "optimization.max_iterations", 40, ge=1,
                                    le=MAX_ITERATIONS),
        ftol=read.number(s, "ftol", "optimization.ftol", 1e-12, gt=0),
        finite_difference_step=read.number(s, "finite_difference_step",
                                           "optimization.finite_difference_step", 1e-4, gt=0, lt=0.5),
        penalty=read.number(s, "penalty", "optimization.penalty", 1e3, gt=0),
        workers=read.integer(s, "workers", "optimization.workers", 1, ge=1),
        static_margin_min=read.number(s, "static_margin_min", "optimization.static_margin_min", None),
        flat_fallback=read.boolean(s, "flat_fallback", "optimization.flat_fallback", True), defaults=defaults,
        jacobian=read.string(s, "jacobian", "optimization.jacobian", "forward", choices=("forward", "central")),
        optimality_tolerance=read.number(s, "optimality_tolerance", "optimization.optimality_tolerance", 1e-6,
                                         gt=0, lt=1),
        sequential=read.boolean(s, "sequential", "optimization.sequential") if "sequential" in s else None,
        intervals=read.string(s, "intervals", "optimization.intervals", "auto", choices=("auto", "linear", "profile")))


def with_sensor_terms(optimization: Optimization, experiments: tuple) -> Optimization:
    """The free sensor error terms of every file reference (config.experiments.SensorModel) as free
    parameters of their experiment: bias_q@flight, scale_u@flight, time_offset@flight, with their
    bounds; a start design starts each where its term starts (none: 0 where the bounds allow)."""
    terms = [(free_name(t.name, e.name), t) for e in experiments if isinstance(e.reference, FileReference)
             for t in e.reference.sensor.free]
    if not terms:
        return optimization
    start = optimization.start
    if isinstance(start, dict):
        start = {**start, **{name: t.start for name, t in terms}}
    return dataclasses.replace(optimization, free=(*optimization.free, *(name for name, _t in terms)),
                               bounds=FrozenDict({**optimization.bounds, **{n: t.bounds for n, t in terms}}),
                               start=start)


def _start(read: Reader, start, free: list, bounds: dict) -> str | dict:
    """optimization.start: similarity, box_centre, or a design inside the bounds."""
    if isinstance(start, dict):
        bases = {split_free(k)[0] for k in free}
        read.unknown(start, set(free) | bases, "optimization.start")   # p gives every p@experiment
        given = start
        start = {k: read.number(given, k if k in given else split_free(k)[0], f"optimization.start.{k}")
                 for k in free}
        for k, value in start.items():
            if k in bounds and not bounds[k][0] <= value <= bounds[k][1]:
                read.problem(f"optimization.start.{k}", f"{shown(value)} is outside its bounds "
                             f"[{shown(bounds[k][0])}, {shown(bounds[k][1])}]")
    elif start not in NAMED_STARTS:
        read.problem("optimization.start", f"{shown(start)} must be similarity, box_centre or a mapping")
    return start


def check_robust(scenario: Scenario, robust: int | None, k: float, check: int | None) -> None:
    """InputError (exit 2) for --robust or --robust-check outside 1 ... MAX_ROBUST_SAMPLES, --robust-k
    not finite or outside 0 ... MAX_ROBUST_K (orchestrator.limits), or no robustness block."""
    problems = option_problems({"robust_k": k, "robust": robust, "robust_check": check}, flag)
    if problems:
        raise InputError("command line", problems)
    if robust is None:
        return
    if scenario.robustness is None:
        raise InputError(scenario.source.name, [f"robustness: missing: --robust {robust} draws its cases "
                                                "from the scenario's robustness: dispersions"])
    scenario.robustness_section()       # what the robust design cannot disperse
