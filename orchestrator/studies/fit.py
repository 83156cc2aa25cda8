"""A fit over the scenario's experiments, and what each experiment determines (docs/matching.md).

The solver of orchestrator.matching.optimize minimises the stacked residual of
orchestrator.matching.experiments.ExperimentSet. At the fit, the residual
Jacobian of each experiment by central differences (2 n more designs, every
experiment flown for each) gives its Fisher information

    F_e = (B_e J_e)^T (B_e J_e),   B_e r_e = (y - y~) / sigma  (the whitened residual)

B_e = 1 for a file reference (its residual is already divided by sigma); for a
component reference B_e = 1 / (sqrt(W_c q_n) sigma_c) with sigma_c from
objective.noise, or the residual RMS of the channel where none is stated.
The Cramer-Rao bounds sd(z_i) >= sqrt((F^-1)_ii) (x bound range in SI) are given
for every experiment alone and for all together (F = sum_e F_e): a parameter
one flight leaves undetermined has a bound far beyond its range there.

At the same fit, each channel's whitened residual is tested for whiteness and the bounds
corrected for its colour (orchestrator.matching.diagnostics: Morelli and Klein), a file
reference's channel that is not white is warned of with its likely causes, and the
well-determined combinations of the parameters are given (orchestrator.matching.combinations);
docs/matching.md, "Residual diagnostics" and "Well-determined combinations".
"""

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from rv6dof.frames import STATE_NAMES

from ..config.experiments import FileReference
from ..config.robustness import Robustness
from ..config.scenario import Scenario
from ..matching.combinations import eigen_directions, named_bounds
from ..matching.design_space import DesignSpace
from ..matching.diagnostics import BAND, coloured_middle, corrected_covariance
from ..matching.evaluation import Evaluation
from ..matching.experiments import ExperimentSet
from ..matching.information import cramer_rao, fisher_information
from ..matching.jacobian import difference_points, slope
from ..matching.optimize import OptimizationResult, Settings, optimise
from ..matching.sensitivity import CENTRAL_STEP, Sensitivity
from .identification import Stage
from .intervals import STOPPED_WHY, ProfileUnavailable, intervals, profile
from .robust_design import RobustObjective, compare_designs
from .weighted_run import WeightedRun, run_weighted
from .whitening import whitening


@dataclass(frozen=True)
class Information:
    crlb: dict          # "all" and each experiment -> {parameter: bound (SI)}
    correlation: np.ndarray
    noise: dict         # experiment -> {channel: (sigma, "stated" | "estimated" | "file")}
    flights: int
    fisher: np.ndarray | None = None    # F of all the experiments, in the scaled parameters (bound range = 1)
    corrected: dict | None = None       # as crlb: corrected for coloured residuals (matching.diagnostics)
    diagnostics: dict | None = None     # experiment -> {channel: ChannelDiagnostics}
    combinations: dict | None = None    # {"named": [...], "directions": [...]} (matching.combinations)
    warnings: tuple = ()                # a channel whose residual is not white, with the likely causes


@dataclass(frozen=True)
class Jacobians:
    """Each experiment's whitened residual Jacobian B_e J_e at a design (scaled parameters),
    its whitened residual B_e r_e there, and its noise (whitening)."""
    whitened: dict      # experiment -> B_e J_e (n_e, n)
    residuals: dict     # experiment -> B_e r_e at the design
    noise: dict         # experiment -> {channel: (sigma, source)}
    centre: dict        # experiment -> Evaluation at the design
    flights: int        # designs flown x experiments

    def fisher(self) -> dict:
        """experiment -> F_e = (B_e J_e)^T (B_e J_e) (matching.information)."""
        return {name: fisher_information(A) for name, A in self.whitened.items()}


def jacobians(scenario: Scenario, experiments: ExperimentSet, space: DesignSpace, design: dict,
              step: float = CENTRAL_STEP, scheme: str = "central") -> Jacobians:
    """Every experiment's whitened residual Jacobian at `design` (matching.jacobian: central, 2 n + 1
    designs, or forward, n + 1), each design flown in every experiment together;
    InformationUnavailable names the first flight that failed."""
    z = space.to_scaled(design)
    pairs = difference_points(z, step, scheme)
    points = [z] + [p for pair in pairs for p in pair]
    each = experiments.each([space.to_design(p) for p in points])
    names = [e.name for e in scenario.experiments]
    width = 1 + (scheme == "central")
    whitened, residuals, noise = {}, {}, {}
    for name in names:
        failed = next((k for k in range(len(points)) if not each[k][name].ok), None)
        if failed is not None:
            sign = "+-"[(failed - 1) % width] if scheme == "central" else "+"
            where = "the fit itself" if failed == 0 else \
                f"{space.free[(failed - 1) // width]} {sign} {step:g} of its bound range"
            raise InformationUnavailable(f"experiment {name}: the flight at {where} failed "
                                         f"({each[failed][name].message})")
        B, noise[name] = whitening(scenario, name, each[0][name])
        columns = [slope(pair[0], each[1 + width * i][name].differenced,
                         pair[1] if scheme == "central" else z,
                         each[2 + width * i][name].differenced if scheme == "central" else each[0][name].differenced)
                   for i, pair in enumerate(pairs)]
        whitened[name] = B[:, None] * each[0][name].chained(np.column_stack(columns))
        residuals[name] = B * each[0][name].residual
    return Jacobians(whitened, residuals, noise, each[0], len(points) * len(names))


def information(scenario: Scenario, experiments: ExperimentSet, space: DesignSpace, design: dict,
                step: float = CENTRAL_STEP) -> Information:
    """Central-difference Jacobians of every experiment at `design`; the bounds per experiment and all."""
    found = jacobians(scenario, experiments, space, design, step)
    names = [e.name for e in scenario.experiments]
    fisher, noise = found.fisher(), found.noise
    middle, diagnostics = {}, {}
    for name in names:
        centre = found.centre[name]
        middle[name], diagnostics[name] = coloured_middle(found.whitened[name], found.residuals[name],
                                                          channel_labels(scenario, name, centre),
                                                          output_rates(scenario, name, centre))
        if not scenario.experiment_named(name).from_file:    # no data: the noise is the stated one, white
            middle[name] = fisher[name]
    fisher["all"] = np.sum([fisher[name] for name in names], axis=0)
    middle["all"] = np.sum([middle[name] for name in names], axis=0)
    bounds = {key: cramer_rao(F) for key, F in fisher.items()}    # an unseen parameter (another
    crlb = {key: dict(zip(space.free, b.si(space.span).tolist(), strict=True))   # experiment's own): inf
            for key, b in bounds.items()}
    data = [e.name for e in scenario.experiments if e.from_file]
    covariance, corrected = corrected_bounds(space, fisher, middle, crlb, data)
    values = {k: float(v) for k, v in design.items()}
    combinations = {"named": named_bounds(space.free, values, space.span,
                                          {"plain": bounds["all"].covariance,
                                           **({"corrected": covariance["all"]} if data else {})}),
                    "directions": eigen_directions(fisher["all"], space.free, values, space.span)}
    return Information({"all": crlb.pop("all"), **crlb}, bounds["all"].correlation, noise,
                       found.flights, fisher["all"],
                       {"all": corrected.pop("all"), **corrected} if corrected else None,
                       diagnostics, combinations, tuple(whiteness_warnings(diagnostics, data)))


def corrected_bounds(space: DesignSpace, fisher: dict, middle: dict, crlb: dict, data: list
                     ) -> tuple[dict, dict | None]:
    """Morelli and Klein's covariance F^-1 middle F^-1 (scaled) of "all" and of each file
    reference's experiment (named in `data`), and its bounds in SI as crlb's (inf where the
    plain bound is); None without a file reference."""
    covariance = {key: corrected_covariance(F, middle[key]) for key, F in fisher.items() if key in [*data, "all"]}
    if not data:
        return covariance, None
    return covariance, {key: {p: math.inf if math.isinf(crlb[key][p]) else math.sqrt(max(c[i, i], 0.0)) * s
                              for i, (p, s) in enumerate(zip(space.free, space.span, strict=True))}
                        for key, c in covariance.items()}


def channel_labels(scenario: Scenario, name: str, evaluation: Evaluation) -> np.ndarray:
    """The channel of every element of the experiment's residual: a file reference's channel
    (its output, and its column where two channels measure one output), a component
    reference's state name; each channel's elements are in sample order (time-major residual)."""
    experiment = scenario.experiment_named(name)
    if isinstance(experiment.reference, FileReference):
        channels = experiment.reference.channels
        outputs = [c.output for c in channels]
        labels = [c.output if outputs.count(c.output) == 1 else f"{c.output} ({c.column})" for c in channels]
        _rows, columns = np.nonzero(experiment.reference.mask())
        return np.array(labels, dtype=object)[columns]
    assert evaluation.residual_channels is not None
    return np.array([STATE_NAMES[k] for k in evaluation.residual_channels], dtype=object)


def output_rates(scenario: Scenario, name: str, evaluation: Evaluation) -> np.ndarray | None:
    """A file reference's fitted outputs' rates dy/dt / sigma (1/s) at its used samples, in the
    residual's order (y = d + sigma r; np.gradient over each channel's own sample times, a gap
    spanned); None for a component reference (its diagnostics fall back to the lag-1 value)."""
    reference = scenario.experiment_named(name).reference
    if not isinstance(reference, FileReference):
        return None
    r = np.asarray(evaluation.residual, dtype=float)
    rows, columns = np.nonzero(reference.mask())
    rate = np.zeros(len(r))
    for j, channel in enumerate(reference.channels):
        used = columns == j
        if used.sum() >= 2:
            rate[used] = np.gradient(r[used] + reference.values[rows[used], j] / channel.sigma,
                                     reference.times[rows[used]])
    return rate


def whiteness_warnings(diagnostics: dict, data: list) -> list[str]:
    """A warning per channel of a file reference (the experiments named in `data`) whose
    residual is not white (Ljung-Box p < WHITE_P). A component reference's residual is model
    error or nothing (a twin's), not noise: its diagnostics are reported, not warned of."""
    warnings = []
    for name in data:
        for channel, found in diagnostics[name].items():
            if found.white:
                continue
            warnings.append(f"experiment {name}, channel {channel}: the residual is not white (Ljung-Box Q "
                            f"{found.ljung_box_q:.1f} over {found.lags} lags, p {found.ljung_box_p:.2g}; "
                            f"{found.outside_band:.0%} of the lags outside +-{BAND:g}/sqrt(N)); likely "
                            f"{'; or '.join(found.causes())}; the corrected bounds allow for its colour")
    return warnings


@dataclass(frozen=True)
class RobustRequest:
    """--robust on a fit: the mean (+ k std) of the stacked cost over `samples` dispersed cases
    of the scenario's robustness: block, from the fit's optimum; both optima compared on
    `check` fresh cases (orchestrator.studies.robust_design)."""
    robustness: Robustness
    samples: int
    k: float = 0.0
    check: int | None = None


@dataclass(frozen=True)
class RobustFit:
    nominal: OptimizationResult         # the fit the robust run started from
    result: OptimizationResult
    comparison: dict | None             # None: stopped before both optima were compared
    settings: dict
    per_experiment: dict                # name -> Evaluation at the fit (nominal) optimum
    design: dict = field(default_factory=dict)  # the nominal optimum it started from
    stopped: str | None = None          # the step a stop request ended, if any


@dataclass(frozen=True)
class Fit:
    result: OptimizationResult          # with --robust, the robust run's (its best design is the result)
    per_experiment: dict        # name -> Evaluation at the result's design
    information: Information | None     # at the fit's own (nominal) optimum
    wall_time_s: float
    information_problem: str | None = None    # why there are no bounds (a neighbour's flight failed)
    robust: RobustFit | None = None
    profile: dict | None = None         # the requested profile (profile()), or {"unavailable": why}
    weighted: WeightedRun | None = None  # the nominal solve under the weighting (its passes, factors)
    stage: Stage | None = None          # the identifiability report and flat fallback, when asked for
    nominal_design: dict = field(default_factory=dict)  # the nominal optimum (after the fallback)
    stopped: str | None = None          # the step a stop request ended, if any
    bounds_flown: int = 0               # flights the bounds' differences added (the report's reused)
    intervals: dict | None = None       # parameter -> its 95 % interval (studies.intervals), or {"unavailable": why}

    @property
    def design(self) -> dict:
        """The result: the robust optimum with --robust, else the nominal one (after the fallback)."""
        if self.robust is not None:
            return self.robust.result.best.design
        return self.nominal_design or self.result.best.design


class InformationUnavailable(RuntimeError):
    """The bounds cannot be computed at this design (a flight of the differences failed)."""


@dataclass(frozen=True)
class Stages:
    """What a fit adds to the solve where its problem allows (None: not asked for).

    target: (states, duration) of the one component reference, for the weighting's channel
    factors (objective.normalise, output_error: studies.weighted_run; config.scenario refuses
    them elsewhere). identification(result, factors, engine) -> Stage: the identifiability
    report and flat fallback at the nominal optimum (studies.identification). on_step(text): told
    as each step after the solve starts. bounds: the Cramer-Rao bounds at the fit (their
    2 n + 1 designs in every experiment), or not."""

    target: tuple | None = None
    identification: Callable | None = None
    on_step: Callable | None = None
    bounds: bool = True                 # False: no Cramer-Rao bounds (a noise relaxation's pass before its last)

    def tell(self, text: str) -> None:
        if self.on_step is not None:
            self.on_step(text)


def fit(scenario: Scenario, engine, starts: list, *, space: DesignSpace | None = None, stages: Stages = Stages(),
        on_iteration=None, should_stop=None, robust: RobustRequest | None = None,
        profile_of: str | None = None) -> Fit:
    """The solver over every experiment from `starts` under the weighting, the identifiability
    report and flat fallback (stages), then the bounds at the nominal optimum; with `profile_of`,
    that parameter's profile there; with `robust`, the robust design from there (robust_fit).
    space: the design space (default the scenario's; optimize adds the static margin). A stop
    request ends the fit after the current step (Fit.stopped names it)."""
    started = time.perf_counter()
    space = space or DesignSpace.for_scenario(scenario)
    experiments = ExperimentSet(engine, scenario)
    states, duration = stages.target or (None, math.nan)
    weighted = run_weighted(scenario, states, duration, experiments, space, starts, on_iteration=on_iteration,
                            should_stop=should_stop)
    result = weighted.result
    stopped = "the fit" if result.status == "interrupted" else None
    design, stage = result.best.design, None
    if stages.identification is not None and not stopped and math.isfinite(result.best.J):
        stages.tell(f"identifiability at the optimum ({2 * len(space.free)} more flights)")
        stage = stages.identification(result, weighted.factors, experiments)
        design = stage.fallback.design
        if should_stop is not None and should_stop():
            stopped = "the identifiability report and flat fallback"
    if stage is not None:
        remember_report(experiments, stage.report.sensitivity)
    per = experiments.each([design])[0]
    experiments.remember(design, per)       # the bounds, intervals and profile start from it: flown once
    report, problem = None, None
    before = experiments.flown
    if stages.bounds and not stopped and all(e.ok for e in per.values()):
        try:
            report = information(scenario, experiments, space, design)
        except (InformationUnavailable, np.linalg.LinAlgError) as error:   # the fit stands without them
            problem = f"no Cramer-Rao bounds: {error}"
    bounds_flown = experiments.flown - before
    found, cut = _intervals_at(scenario, experiments, space, design, report, stages, should_stop)
    stopped = stopped or cut
    profiled = None
    if profile_of is not None:
        profiled = {"unavailable": f"the fit ended {result.status}"}
        if not stopped and all(e.ok for e in per.values()):
            try:
                if profile_of not in space.free:
                    raise ProfileUnavailable(f"{profile_of} is not one of the free parameters {', '.join(space.free)}")
                profiled = profile(scenario, experiments, space, design, profile_of)
            except ProfileUnavailable as error:
                profiled = {"unavailable": f"no profile of {profile_of}: {error}"}
    robust_run = None
    if robust is not None and not stopped and all(e.ok for e in per.values()) \
            and not (should_stop is not None and should_stop()):
        robust_space = stage.fallback.space if stage is not None and stage.fallback.space else space
        robust_run = robust_fit(scenario, experiments, robust_space, result, design, per, robust, weighted.factors,
                                stages, on_iteration, should_stop)
        stopped = robust_run.stopped
        per = experiments.each([robust_run.result.best.design])[0]
    return Fit(robust_run.result if robust_run else result, per, report, time.perf_counter() - started, problem,
               robust_run, profiled, weighted, stage, design, stopped, bounds_flown, found)


def _intervals_at(scenario: Scenario, experiments: ExperimentSet, space: DesignSpace, design: dict,
                  report: Information | None, stages: Stages, should_stop) -> tuple[dict | None, str | None]:
    """The 95 % intervals at the fit (studies.intervals) where it has bounds and no stop was
    requested, and the step's name if a stop request cut them short."""
    if report is None or report.fisher is None or (should_stop is not None and should_stop()):
        return None, None
    found = intervals(scenario, experiments, space, design, report.fisher, report.crlb["all"],
                      scenario.optimization.intervals, stages.tell, should_stop)
    cut = any(isinstance(f, dict) and f.get("why") == STOPPED_WHY for f in found.values())
    return found, "the 95 % intervals" if cut else None


def remember_report(experiments: ExperimentSet, sensitivity: Sensitivity) -> None:
    """The identifiability report's flights (its centre and 2 n central-difference neighbours,
    at the step of the bounds' differences; one experiment) for the bounds: flown once."""
    (name,) = [e.name for e in experiments.scenario.experiments]
    for evaluation in (sensitivity.centre, *sensitivity.plus, *sensitivity.minus):
        experiments.remember(evaluation.design, {name: evaluation})


def robust_fit(scenario: Scenario, experiments: ExperimentSet, space: DesignSpace, nominal: OptimizationResult,
               design: dict, fitted: dict, robust: RobustRequest, factors=None, stages: Stages = Stages(),
               on_iteration=None, should_stop=None) -> RobustFit:
    """The robust design of a fit: the solver on RobustObjective over the stacked experiments
    (every dispersed case flown in every experiment: ExperimentSet.stream) from the nominal
    optimum `design`, under the nominal's channel factors, then both optima on `check` fresh
    cases (seed + 1)."""
    robustness = robust.robustness
    objective = RobustObjective(experiments, scenario, robustness, robust.samples, robustness.seed, robust.k,
                                factors=factors)
    options = {} if should_stop is None else {"should_stop": should_stop}
    stages.tell(f"robust optimisation over {robust.samples} dispersed cases per design")
    result = optimise(space, objective, [("robust", design)], Settings.of(scenario.optimization),
                      on_iteration=on_iteration, **options)
    check = robust.check or robustness.samples
    comparison, stopped = None, "the robust optimisation" if result.status == "interrupted" else None
    if not stopped:
        stages.tell(f"comparing the nominal and robust optima on {check} fresh cases each")
        comparison = compare_designs(experiments, scenario, robustness,
                                     {"nominal": design, "robust": result.best.design}, check, robustness.seed + 1,
                                     factors, should_stop=should_stop)
        stopped = "the comparison of the nominal and robust optima" if comparison is None else None
    settings = {"samples": robust.samples, "k": robust.k, "seed": robustness.seed,
                "trajectories": objective.trajectories,
                "check_samples": check, "check_seed": robustness.seed + 1}
    return RobustFit(nominal, result, comparison, settings, fitted, design, stopped)
