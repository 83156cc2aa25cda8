"""The public Python API (docs/api.md): load a scenario, simulate, optimise, identify, the
performance surface and the Monte Carlo robustness study, each returning a frozen result.

Everything else under `orchestrator` is internal and may change between versions. The
`trajmatch` package re-exports exactly this module's __all__. Bad input raises InputError
(the message names the file, key and value), a failed run RunError; numbers are SI.
"""

import math
from dataclasses import dataclass, field
from numbers import Real
from pathlib import Path
from types import MappingProxyType
from typing import Mapping

import numpy as np

from .config.scenario import Scenario
from .config.scenario import load_scenario as _load_scenario
from .errors import InputError, RunError, shown
from .limits import option_problems
from .paths import PROJECT_ROOT
from .progress import IterationProgress, PointProgress, Tracker, progress_problem, sink_for
from .runtime.blas import one_blas_thread

EXAMPLE_SCENARIO = PROJECT_ROOT / "models" / "scenarios" / "example.yaml"
"""The worked example (README, "Worked example"), in a checkout or an installed package."""

__all__ = ["EXAMPLE_SCENARIO", "FlightRanking", "IdentifiabilityResult", "InputError", "OptimisationResult",
           "RobustnessResult", "RunError", "Scenario", "SimulationResult", "SurfaceResult", "identify", "load_scenario",
           "optimise", "optimize", "rank_flights", "robustness", "simulate", "surface"]


def _frozen(value):
    """A deep read-only copy: mappings as read-only views of copies, lists, tuples and numpy
    arrays as tuples (nested, as result.json's lists), sets as frozensets; the rest (numbers,
    text, paths) as is. It shares no container with the job's summary."""
    if isinstance(value, Mapping):
        return MappingProxyType({key: _frozen(item) for key, item in value.items()})
    if isinstance(value, np.ndarray):
        value = value.tolist()
        if not isinstance(value, list):        # a 0-d array: its number
            return value
    if isinstance(value, (list, tuple)):
        return tuple(_frozen(item) for item in value)
    if isinstance(value, (set, frozenset)):
        return frozenset(_frozen(item) for item in value)
    return value


def _tables(flown: Mapping) -> Mapping:
    """experiment -> run -> _table of each Trajectory the job flew, as read-only views."""
    return MappingProxyType({experiment: MappingProxyType({run: _table(t) for run, t in runs.items()})
                             for experiment, runs in flown.items()})


def _table(trajectory) -> np.ndarray:
    """A Trajectory as fmpy.simulate_fmu returns a run: a structured array of float64 fields,
    "time" (s) then each output recorded (SI), in the trajectory's (the FMU's) order. Read only
    for good: its memory is a bytes object, so flags.writeable cannot be set back."""
    dtype = np.dtype([("time", np.float64)] + [(name, np.float64) for name in trajectory.names])
    table = np.empty(len(trajectory.times), dtype)
    table["time"] = trajectory.times
    for i, name in enumerate(trajectory.names):
        table[name] = trajectory.values[:, i]
    return np.frombuffer(table.tobytes(), dtype)


@dataclass(frozen=True)
class SimulationResult:
    """One candidate design flown beside the reference (`simulate`)."""

    ok: bool
    message: str
    design: Mapping                  # parameter -> value (SI)
    J: float                         # sum_i W_i integral (x_i - x~_i)^2 dt (m^2/s, rad^2/s parts)
    epsilon: float                   # SMM epsilon, max over the weighted channels (fraction)
    J_channels: Mapping              # channel name -> J_i
    epsilon_channels: Mapping        # channel name -> epsilon_i
    out: Path | None = None          # the run folder (result.json, report.html, figures) if written
    summary: Mapping = field(default_factory=lambda: _frozen({}), repr=False)    # result.json's content
    trajectories: Mapping = field(default_factory=lambda: _tables({}), repr=False)
    """experiment ("experiment") -> run ("target", "candidate"; "no_thrust" with a motor and
    `out`) -> read-only structured array: "time" (s), then every output recorded (SI)."""

    def _repr_html_(self) -> str:
        """Jupyter's display: orchestrator.report.notebook (every text escaped)."""
        from .report.notebook import simulation_html

        return simulation_html(self)


@dataclass(frozen=True)
class OptimisationResult:
    """`optimise`: a single-experiment scenario's similarity start, SLSQP and identifiability
    report, or the fit of a scenario with experiments: (each experiment flown at every design)."""

    status: str                      # orchestrator.matching.status.RunStatus: converged | stopped | interrupted
    message: str
    parameters: Mapping              # the optimum (every free parameter)
    initial_guess: Mapping           # the start: the similarity guess; a fit: its best local optimum's start
    J: float                         # a fit: sum_e w_e J_e over its experiments
    J_initial: float                 # J at initial_guess
    epsilon: float                   # a fit: the largest over its experiments
    J_channels: Mapping              # a fit: sum_e w_e J_e,i
    epsilon_channels: Mapping
    iterations: int
    evaluations: int
    out: Path
    summary: Mapping = field(repr=False)
    crlb: Mapping = field(default_factory=lambda: _frozen({}))
    """parameter -> 1-sigma Cramer-Rao bound (SI) at the optimum, of every experiment together
    (empty when there is no report: stopped first, or a flight of its differences failed)."""
    experiments: Mapping = field(default_factory=lambda: _frozen({}))
    """A fit: experiment -> its weight, J, epsilon, J_channels, epsilon_channels, reference and
    crlb (its own bounds); empty for a single-experiment scenario."""
    trajectories: Mapping = field(default_factory=lambda: _tables({}), repr=False)
    """experiment (a single-experiment scenario's: "experiment") -> run -> read-only structured
    array ("time" (s), then every output recorded, SI): "target" (a component reference),
    "measured" (a file reference's samples, nan where a cell is missing), "optimum"; a
    single-experiment scenario's also "guess" (and "nominal", "no_thrust" when flown)."""
    intervals: Mapping = field(default_factory=lambda: _frozen({}))
    """parameter -> its 95 % interval at the optimum (orchestrator.studies.intervals): method
    ("linear": estimate +- 1.96 crlb, where chi-square is quadratic over it; "profile": the
    profile likelihood's), lower, upper, lower_open, upper_open (the end is the bound), why;
    empty where the cost is no chi-square (a component reference without stated noise) or there
    is no report."""

    def _repr_html_(self) -> str:
        """Jupyter's display: orchestrator.report.notebook (every text escaped)."""
        from .report.notebook import optimisation_html

        return optimisation_html(self)


@dataclass(frozen=True)
class IdentifiabilityResult:
    """Sensitivities, Fisher information and Cramer-Rao bounds at a design (`identify`)."""

    design: Mapping
    free: tuple
    eigenvalues: tuple
    condition_number: float
    crlb: Mapping                    # parameter -> 1-sigma Cramer-Rao bound (SI)
    flat: tuple                      # the flat directions' descriptions
    summary: Mapping = field(repr=False)

    def _repr_html_(self) -> str:
        """Jupyter's display: orchestrator.report.notebook (every text escaped)."""
        from .report.notebook import identifiability_html

        return identifiability_html(self)


@dataclass(frozen=True)
class FlightRanking:
    """The scenario's candidate flights ranked by how much each shrinks the chosen parameters'
    Cramer-Rao bounds (`rank_flights`)."""

    parameters: tuple                # the chosen parameters
    criterion: str                   # A or D
    current: Mapping                 # parameter -> bound (SI) of the scenario's own experiments
    ranked: tuple                    # flight name, best first
    flights: Mapping                 # name -> its shrink, bounds (SI) and rank, or why it was not flown
    summary: Mapping = field(repr=False)

    def _repr_html_(self) -> str:
        """Jupyter's display: orchestrator.report.notebook (every text escaped)."""
        from .report.notebook import flight_ranking_html

        return flight_ranking_html(self)


@dataclass(frozen=True)
class SurfaceResult:
    """J over a grid of two design parameters and its cuts (`surface`)."""

    points: int
    ok: int
    failed: int
    slice: Mapping                   # the non-axis parameters' values
    best: Mapping | None             # the best feasible grid point: {"design": ..., "J": ...}
    out: Path
    summary: Mapping = field(repr=False)

    def _repr_html_(self) -> str:
        """Jupyter's display: orchestrator.report.notebook (every text escaped)."""
        from .report.notebook import surface_html

        return surface_html(self)


@dataclass(frozen=True)
class RobustnessResult:
    """The Monte Carlo over the scenario's dispersions (`robustness`)."""

    samples: int
    ok: int
    failed: int
    J: Mapping                       # statistics: n, mean, std, min, p05, p50, p95, max
    epsilon: Mapping                 # the same, and probability (of epsilon <= the tolerance)
    out: Path
    summary: Mapping = field(repr=False)

    def _repr_html_(self) -> str:
        """Jupyter's display: orchestrator.report.notebook (every text escaped)."""
        from .report.notebook import robustness_html

        return robustness_html(self)


def load_scenario(path) -> Scenario:
    """The scenario of a YAML file (InputError names every problem in it)."""
    return _load_scenario(Path(path))


def _scenario(scenario) -> Scenario:
    return scenario if isinstance(scenario, Scenario) else load_scenario(scenario)


def _check(function: str, **options) -> None:
    """InputError naming `function`'s argument for a run option outside its stated limit (the
    CLI's check, orchestrator.limits.option_problems), before anything is loaded or flown."""
    problems = option_problems(options)
    if problems:
        raise InputError(f"{function}()", problems)


def _tracker(function: str, progress, total: int | None, unit: str) -> Tracker:
    """The Tracker of a `progress` argument (orchestrator.progress.sink_for); InputError naming
    `function` for one that is none of None, a bool or a function."""
    problem = progress_problem(progress)
    if problem:
        raise InputError(f"{function}()", [problem])
    return Tracker(function, total, sink_for(progress, unit=unit))


def _design(scenario: Scenario, design: Mapping | None) -> dict:
    """The candidate's design with `design`'s values over it; InputError for a design that is
    not {name: number}, a name a design cannot hold (the CLI's rule, design_name_problem) or
    a design that cannot be a vehicle (mass_property_problems)."""
    from .config.design import design_name_problem
    from .config.parameters import mass_property_problems

    if design is not None and not isinstance(design, Mapping):
        raise InputError("design", [f"design {shown(design)}: must be a mapping {{parameter: value (SI)}}"])
    given, problems = {}, []
    for name, value in (design or {}).items():
        if not isinstance(name, str):
            problems.append(f"design {shown(name)}: must be a parameter's name (a string)")
        elif problem := design_name_problem(name):
            problems.append(f"design {name}: {problem}")
        elif isinstance(value, bool) or not isinstance(value, Real) or not math.isfinite(value):
            problems.append(f"design {name}: {shown(value)} must be a finite number (SI)")
        else:
            given[name] = float(value)
    if problems:
        raise InputError("design", problems)
    full = {**scenario.design(scenario.objective.candidate), **given}
    problems = [f"design {name}: {reason}" for name, reason in mass_property_problems(full)]
    if problems:
        raise InputError("design", problems)
    return full


def _out(out, force: bool, scenario: Scenario):
    from .io.output_folder import OutputFolder

    return OutputFolder(out, force, scenario.inputs)


@one_blas_thread()
def simulate(scenario, design: Mapping | None = None, *, out=None, force: bool = False) -> SimulationResult:
    """Fly `design` (the candidate's values, overridden by these) beside the reference; the
    result's `trajectories` hold both flights. With `out`, write the run folder as `trajmatch
    simulate` does."""
    from .jobs import simulate_job

    scenario = _scenario(scenario)
    full = _design(scenario, design)
    flown: dict = {}
    if out is None:
        s = _frozen(simulate_job(scenario, full, None, on_flown=flown.update))
        path = None
    else:
        with _out(out, force, scenario) as folder:
            s = _frozen(simulate_job(scenario, full, folder, on_flown=flown.update))
        path = folder.path
    return SimulationResult(s["ok"], s["message"], s["design"], s["J"], s["epsilon"], s["J_channels"],
                            s["epsilon_channels"], path, s, _tables(flown))


@one_blas_thread()
def optimise(scenario, out, *, force: bool = False, multistart: int = 0, seed: int = 0,
             workers: int | None = None, start: str | None = None, robust: int | None = None,
             robust_k: float = 0.0, robust_check: int | None = None, progress=None) -> OptimisationResult:
    """`trajmatch optimize`: for a single-experiment scenario the similarity guess, SLSQP, the
    identifiability report and the flat fallback; for one with experiments: the fit and its
    Cramer-Rao bounds. Writes the run folder `out` (result.json, report.html, figures and CSVs;
    docs/results.md). start: similarity or box_centre (None: the scenario's optimization.start).
    robust = N: then the robust design over N dispersed cases of the scenario's robustness:
    block (mean + robust_k std of the cost), compared with the nominal one on robust_check fresh
    cases (`--robust`). The result's `trajectories` hold the flights of its outputs (the job flies
    none more for them but, in a fit, the optimum once per experiment: its engine keeps scores,
    not flights). progress: None or False (default) nothing; True a bar on standard error (plain
    lines when it is not a terminal); a function: called with each ProgressEvent (an iteration:
    done the iterations so far, of every start; a step of the single-experiment plan)."""
    from .config.scenario import check_robust, start_problem
    from .jobs import Listeners, RunRequest, named_start_problem, optimize_job

    _check("optimise", workers=workers, multistart=multistart, seed=seed)
    tracker = _tracker("optimise", progress, None, "it")
    problem = named_start_problem(start)
    if problem:
        raise InputError("optimise()", [f"start {problem}"])
    scenario = _scenario(scenario)
    if workers is None:
        problems = option_problems({"workers": scenario.optimization.workers}, "optimization.{}".format)
        if problems:
            raise InputError(scenario.source.name, problems)
    problem = start_problem(start, scenario.experiments)
    if problem:
        raise InputError("optimise()", [f"start: {problem}"])
    check_robust(scenario, robust, robust_k, robust_check)
    config = scenario.optimization
    tracker.total = config.max_iterations * (1 + multistart + (1 if robust else 0))
    iterations = IterationProgress(tracker, config.method, config.max_iterations)
    flown: dict = {}
    listeners = Listeners(on_iteration=iterations.on_iteration, on_flown=flown.update, on_step=iterations.on_step)
    request = RunRequest(multistart=multistart, seed=seed, workers=workers, start=start, robust=robust or 0,
                         robust_k=robust_k, robust_check=robust_check)
    try:
        with _out(out, force, scenario) as folder:
            s = optimize_job(scenario, folder, request, listeners)
    finally:
        tracker.close()
    return _optimisation_result(_frozen(s), folder.path, _tables(flown))


def _optimisation_result(s: Mapping, out: Path, trajectories: Mapping = MappingProxyType({})) -> OptimisationResult:
    """The result of optimize_job's (frozen) summary and _tables of its flights."""
    report = s["cramer_rao"].get("bounds", {})
    experiments = _frozen({name: {**e, "crlb": report.get(name, {})} for name, e in s["experiments"].items()})
    if "J_initial" in s:        # one component reference: J at the similarity guess, its identifiability report
        crlb, J_initial = s["identifiability"].get("crlb", _frozen({})), s["J_initial"]
    else:
        crlb, J_initial = report.get("all", _frozen({})), s["J_start"]
    return OptimisationResult(s["status"], s["message"], s["parameters"], s["initial_guess"], s["J"], J_initial,
                              s["epsilon"], s["J_channels"], s["epsilon_channels"], s["iterations"],
                              s["evaluations"], out, s, crlb, experiments, trajectories,
                              _frozen({k: v for k, v in s.get("intervals", {}).items() if k != "unavailable"}))


optimize = optimise


@one_blas_thread()
def identify(scenario, design: Mapping | None = None, *, out=None, force: bool = False) -> IdentifiabilityResult:
    """The identifiability report at `design` (2 n + 1 flights); with `out`, its files."""
    from .jobs import identify_job

    scenario = _scenario(scenario)
    full = _design(scenario, design)
    if out is None:
        s = identify_job(scenario, full)
    else:
        with _out(out, force, scenario) as folder:
            s = identify_job(scenario, full, folder)
    s = _frozen(s)
    if "identifiability" not in s:          # not one component reference: the bounds of every experiment
        c = s["cramer_rao"]
        if "unavailable" in c:
            raise RunError(c["unavailable"])
        return IdentifiabilityResult(s["design"], tuple(s["parameters"]), tuple(c["eigenvalues"]),
                                     c["condition_number"], c["bounds"]["all"], (), s)
    report = s["identifiability"]
    return IdentifiabilityResult(s["design"], report["free"], tuple(report["eigenvalues"]), report["condition_number"],
                                 report["crlb"], tuple(f["words"] for f in report["flat"]), s)


@one_blas_thread()
def rank_flights(scenario, design: Mapping | None = None, *, out=None, force: bool = False) -> FlightRanking:
    """The scenario's flight_design: candidates ranked at `design` (docs/matching.md, "Experiment
    design"); with `out`, flight_design.json and report.html. RunError when the scenario's own
    bounds cannot be computed."""
    from .jobs import rank_flights_job

    scenario = _scenario(scenario)
    full = _design(scenario, design)
    if out is None:
        s = rank_flights_job(scenario, full)
    else:
        with _out(out, force, scenario) as folder:
            s = rank_flights_job(scenario, full, folder)
    if s["status"] == "failed":
        raise RunError(s["message"])
    s = _frozen(s)
    return FlightRanking(tuple(s["parameters"]), s["criterion"], s["current"]["bounds"],
                         tuple(f["name"] for f in s["flights"] if "rank" in f),
                         MappingProxyType({f["name"]: f for f in s["flights"]}), s)


def _engine(workers: int | None, scheduler: str | None):
    from .engines import EngineChoice

    if workers is None and scheduler is None:
        return EngineChoice("serial")
    return EngineChoice("dask", workers=workers, scheduler=scheduler)


@one_blas_thread()
def surface(scenario, out, *, x: str = "Ixx", y: str = "I", grid: tuple[int, int] = (41, 41),
            fix: Mapping | None = None, optimum: Mapping | None = None, cut_points: int | None = None,
            workers: int | None = None, scheduler: str | None = None, resume: bool = False,
            force: bool = False, progress=None) -> SurfaceResult:
    """J over (x, y) on the slice through `optimum` (docs/scale.md); serial in this process
    unless `workers` (a local Dask cluster) or `scheduler` is given. progress: as optimise's
    (done the points in the run folder)."""
    from .studies.surface import plan_surface, surface_job

    _check("surface", grid=grid, cut_points=cut_points, workers=workers)
    tracker = _tracker("surface", progress, None, "pt")
    points = PointProgress(tracker)
    scenario = _scenario(scenario)
    plan = plan_surface(scenario, x=x, y=y, grid=tuple(grid), fix=dict(fix or {}),
                        optimum=dict(optimum) if optimum else None, cut_points=cut_points)
    try:
        s = _frozen(surface_job(scenario, plan, out, engine=_engine(workers, scheduler), resume=resume, force=force,
                                on_start=points.on_start, on_point=points.on_point))
    finally:
        tracker.close()
    return SurfaceResult(s["points"], s["ok"], s["failed"], s["slice"], s["best_feasible_grid_point"] or None,
                         Path(s["output"]), s)


@one_blas_thread()
def robustness(scenario, out, *, design: Mapping | None = None, samples: int | None = None,
               seed: int | None = None, workers: int | None = None, scheduler: str | None = None,
               resume: bool = False, force: bool = False, progress=None) -> RobustnessResult:
    """The Monte Carlo over the scenario's `robustness:` dispersions around `design` (the
    candidate's values overridden by these); serial unless `workers` or `scheduler`.
    progress: as optimise's (done the points in the run folder: the samples and the two designs)."""
    from .studies.robustness import robustness_job

    _check("robustness", samples=samples, seed=seed, workers=workers)
    tracker = _tracker("robustness", progress, None, "pt")
    points = PointProgress(tracker)
    scenario = _scenario(scenario)
    try:
        s = _frozen(robustness_job(scenario, scenario.robustness_section(), _design(scenario, design), out,
                                   samples=samples, seed=seed, engine=_engine(workers, scheduler), resume=resume,
                                   force=force, on_start=points.on_start, on_point=points.on_point))
    finally:
        tracker.close()
    return RobustnessResult(s["samples"], s["ok"], s["failed"], s["J"], s["epsilon"], Path(s["output"]), s)
