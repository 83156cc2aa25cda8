"""Several experiments matched by one design: one residual, stacked (docs/matching.md).

Each experiment of the scenario's `experiments:` has its own start, environment,
reference and weight w_e. Its residual r_e comes from
 - a component reference: the method's sqrt(W_c q_n) (x_c - x~_c) on the grid
   (an Evaluator on the experiment's own single-experiment scenario), or
 - a file reference: (y_c(t_k) - d_c,k) / sigma_c at the file's own sample
   times t_k, gaps and samples outside the window masked. The candidate is flown
   on the master grid t_n = n h up to the last sample used, and its outputs are
   interpolated to t_k by the not-a-knot cubic spline through the grid values:
   the error is O(h^4 max|y|) (docs/matching.md measures it: far below the noise).
The fit's residual is r = (sqrt(w_1) r_1, sqrt(w_2) r_2, ...), so J = sum_e w_e J_e.
ExperimentSet sends every experiment of every design to the engine together
(a pool or a cluster flies them in parallel); ExperimentEvaluator is what each
engine process holds.
"""

import dataclasses
import inspect
import math
from collections import OrderedDict

import numpy as np

from rv6dof.frames import STATE_NAMES

from ..config.experiments import TIME_OFFSET, FileReference, MatchExperiment
from ..config.scenario import Scenario
from ..fmi.master import FmuSession
from .cases import Case, CaseEvaluator, CaseResult
from .evaluation import Evaluation
from .loss import residual_slope, robust_residual
from .metrics import cost_of, epsilon_from_scales


def sample_residual(reference: FileReference, sample_values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(r, channel index) at the used samples: (y - d) / sigma, time-major; the channel index is
    the output's STATE_NAMES index (-1 for another output)."""
    mask = reference.mask()
    sigma = np.array([c.sigma for c in reference.channels])
    scaled = (sample_values - reference.values) / sigma[None, :]
    index = np.array([STATE_NAMES.index(c.output) if c.output in STATE_NAMES else -1 for c in reference.channels])
    rows, columns = np.nonzero(mask)
    return scaled[rows, columns], index[columns].astype(np.int16)


def sample_epsilon(reference: FileReference, samples: np.ndarray) -> tuple[float, np.ndarray]:
    """The SMM epsilon against a file (orchestrator.matching.metrics.epsilon_from_scales): per
    state channel max |y - d| / max |d| over its used samples; 0 for the channels it lacks."""
    mask = reference.mask()
    scale, difference, measured = (np.zeros(len(STATE_NAMES)) for _ in range(3))
    for j, channel in enumerate(reference.channels):
        if channel.output in STATE_NAMES and mask[:, j].any():
            k, used = STATE_NAMES.index(channel.output), mask[:, j]
            scale[k] = np.max(np.abs(reference.values[used, j]))
            difference[k] = np.max(np.abs(samples[used, j] - reference.values[used, j]))
            measured[k] = 1.0
    return epsilon_from_scales(scale, difference, measured > 0)


def interpolate(grid_times: np.ndarray, values: np.ndarray, times: np.ndarray) -> np.ndarray:
    """Each column of values (n_grid, c) at `times`: the not-a-knot cubic spline through the grid
    values (the method stated above; error O(h^4)). scipy.interpolate is imported here, by
    the file references that need it (0.4 s of a lockstep command's start otherwise)."""
    from scipy.interpolate import CubicSpline

    return CubicSpline(grid_times, values, axis=0)(times)


def fitted_samples(reference: FileReference, trajectory, design: dict | None = None) -> np.ndarray:
    """(n_samples, n_channels): what each reference channel's sensor reads of the flight at the
    file's sample times: (1 + scale_c) y_c(t_k - time_offset) + bias_c (interpolate; the terms
    the design's, or fixed, or none: orchestrator.config.experiments.SensorModel). `trajectory`
    (orchestrator.fmi.master.Trajectory) holds the channels; `design` the experiment's values."""
    sensor, design = reference.sensor, design or {}
    columns = [trajectory.names.index(c.output) for c in reference.channels]
    times = reference.times - sensor.value(TIME_OFFSET, design)
    samples = interpolate(trajectory.times, trajectory.values[:, columns], times)
    if not sensor.terms:
        return samples
    scale = np.array([sensor.value(f"scale_{c.output}", design) for c in reference.channels])
    bias = np.array([sensor.value(f"bias_{c.output}", design) for c in reference.channels])
    return (1.0 + scale)[None, :] * samples + bias[None, :]


def experiment_case(scenario: Scenario, case: Case, name: str) -> Case:
    """A case of the top-level scenario as experiment `name` flies it: its design resolved for that
    experiment (Scenario.experiment_design), and each condition moved from the experiment's own
    start and environment by what the case moves it from the top-level one (a dispersion drawn
    around the top-level values shifts every experiment alike; an aero scale, nominal 1, is kept)."""
    e = scenario.experiment_named(name)
    top, own = scenario.environment, e.environment

    def moved(values: dict) -> dict:
        return {k: v + (own[k] - top[k]) if k in top and k in own else v for k, v in values.items()}

    start = {k: v + (getattr(e.initial_state, k) - getattr(scenario.initial_state, k)) for k, v in case.start.items()}
    return dataclasses.replace(case, design=scenario.experiment_design(case.design, name), start=start,
                               shared=moved(case.shared), candidate=moved(case.candidate), experiment=name)


FLIGHTS_KEPT = 32
"""Flights a file reference's evaluator keeps (a Jacobian's centre and its columns, twice over)."""


OUTLIER_SIGMA = 5.0
"""A sample whose residual exceeds this many sigma is listed as an outlier (Gaussian noise passes
it once in 1.7 million samples)."""
OUTLIERS_LISTED = 50


def outliers(reference: FileReference, samples: np.ndarray, limit: float = OUTLIER_SIGMA) -> dict:
    """result.json's outliers of one file reference at a design: the used samples whose residual
    (fitted - measured) / sigma exceeds `limit` in size, largest first (at most OUTLIERS_LISTED),
    each with its line, time, channel, residual and weight in the reference's loss."""
    from .loss import weights

    mask = reference.mask()
    sigma = np.array([c.sigma for c in reference.channels])
    scaled = np.where(mask, (samples - reference.values) / sigma[None, :], 0.0)
    rows, columns = np.nonzero(np.abs(scaled) > limit)
    order = np.argsort(-np.abs(scaled[rows, columns]), kind="stable")
    listed = [{"line": int(reference.lines[k]) if reference.lines is not None else int(k) + 1,
               "time_s": float(reference.times[k]), "channel": reference.channels[j].output,
               "residual_sigma": float(scaled[k, j]),
               "weight": float(weights(reference.loss, np.array([scaled[k, j]]))[0])}
              for k, j in zip(rows[order][:OUTLIERS_LISTED], columns[order][:OUTLIERS_LISTED], strict=True)]
    return {"limit_sigma": limit, "count": int(len(rows)), "loss": reference.loss.kind,
            "loss_scale_sigma": reference.loss.scale, "listed": listed}


class DataEvaluator:
    """The candidate flown from an experiment's start and scored against a file reference."""

    def __init__(self, scenario: Scenario, experiment: MatchExperiment, fmu_path):
        assert isinstance(experiment.reference, FileReference)
        self.scenario = dataclasses.replace(scenario, initial_state=experiment.initial_state,
                                            environment=dict(experiment.environment), experiments=())
        self.reference = experiment.reference
        self.session = FmuSession(fmu_path, ("candidate",))
        used_times = self.reference.times[self.reference.mask().any(axis=1)]
        step = scenario.experiment.step
        last = used_times[-1] - self.reference.sensor.offsets()[0]     # an early clock: flown past the tags
        self.n_steps = max(1, int(math.ceil(last / step - 1e-9)))      # the spline: two grid points
        self.outputs = tuple(dict.fromkeys(STATE_NAMES + tuple(c.output for c in self.reference.channels)))
        self._flights: OrderedDict = OrderedDict()

    def fly(self, design: dict, overrides: dict | None = None, scenario: Scenario | None = None):
        """The candidate's trajectory, ok and message: `design` flown from the experiment's start
        and environment (or `scenario`'s: a case's conditions, Case.scenario_for). The last
        FLIGHTS_KEPT flights are kept by their FMU parameters: a design that differs from one of
        them only in sensor error terms (a Jacobian column of a bias) is not flown again (a
        flight is a deterministic function of its parameters)."""
        s = scenario or self.scenario
        parameters = {**s.fmu_parameters(s.objective.candidate, design), **(overrides or {})}
        key = tuple(sorted(parameters.items()))
        if key in self._flights:
            self._flights.move_to_end(key)
            return self._flights[key]
        outcome = self.session.instances["candidate"].run(parameters, self.outputs, s.experiment.step,
                                                          n_steps=self.n_steps)
        flight = (outcome.trajectory, outcome.ok, outcome.message)
        if self.reference.sensor.free:          # only then can a design come back with the same flight
            self._flights[key] = flight
            if len(self._flights) > FLIGHTS_KEPT:
                self._flights.popitem(last=False)
        return flight

    def evaluate_case(self, case: Case) -> CaseResult:
        """The case's candidate under its conditions (start, environment, aero scales: the data
        are what they are, so they move the candidate alone) against the file."""
        return CaseResult.of(self.evaluate(case.design, case.candidate or None, case.scenario_for(self.scenario)))

    def evaluate(self, design: dict, overrides: dict | None = None, scenario: Scenario | None = None) -> Evaluation:
        design = {k: float(v) for k, v in design.items()}
        if not all(math.isfinite(v) for v in design.values()):
            return Evaluation.failed(design, f"non-finite design {design}")
        sensor = self.reference.sensor
        trajectory, ok, message = self.fly({k: v for k, v in design.items() if sensor.term(k) is None},
                                           overrides, scenario)
        if not ok or len(trajectory.times) != self.n_steps + 1:
            return Evaluation.failed(design, message or "the candidate stopped early")
        samples = fitted_samples(self.reference, trajectory, design)
        plain, channels = sample_residual(self.reference, samples)
        loss = self.reference.loss
        r = robust_residual(loss, plain)
        J, J_channels = cost_of(r, channels)
        epsilon, eps = sample_epsilon(self.reference, samples)
        if not loss.robust:
            return Evaluation(design, True, J, tuple(J_channels), epsilon, tuple(eps), "", r, channels)
        return Evaluation(design, True, J, tuple(J_channels), epsilon, tuple(eps), "", r, channels, plain,
                          residual_slope(loss, plain))

    def close(self) -> None:
        self.session.close()


class ExperimentEvaluator:
    """One evaluator per experiment (each with its own FMU instances); cases name their experiment."""

    def __init__(self, scenario: Scenario, fmu_path=None):
        fmu_path = fmu_path or scenario.fmu
        self.scenario = scenario
        self.evaluators: dict = {}
        try:
            for e in scenario.experiments:
                self.evaluators[e.name] = DataEvaluator(scenario, e, fmu_path) if e.from_file \
                    else CaseEvaluator(scenario.for_experiment(e.name), fmu_path)
        except BaseException:
            self.close()
            raise

    def evaluate_case(self, case: Case) -> CaseResult:
        return self.evaluators[case.experiment].evaluate_case(dataclasses.replace(case, experiment=""))

    def use_nominal(self) -> None:
        """Every experiment's evaluator back under its own conditions (CaseEvaluator.use_nominal)."""
        for evaluator in self.evaluators.values():
            if isinstance(evaluator, CaseEvaluator):
                evaluator.use_nominal()

    def close(self) -> None:
        for evaluator in self.evaluators.values():
            evaluator.close()

    def __enter__(self):
        return self

    def __exit__(self, *_exc):
        self.close()


def case_evaluator(scenario: Scenario, fmu_path=None):
    """What an engine process holds: an ExperimentEvaluator with experiments:, else a CaseEvaluator."""
    return ExperimentEvaluator(scenario, fmu_path) if scenario.experiments else CaseEvaluator(scenario, fmu_path)


def stack(design: dict, named: list[tuple[MatchExperiment, Evaluation]]) -> Evaluation:
    """One Evaluation of the fit: J = sum w_e J_e, r = (sqrt(w_e) r_e ...), epsilon the largest
    experiment's (of its weighted channels), epsilon_channels each channel's largest."""
    failed = [(e, ev) for e, ev in named if not ev.ok]
    if failed:
        (experiment, evaluation), = failed[:1]
        if len(named) == 1 and experiment.name == Scenario.SINGLE:     # the short form names no experiment
            return Evaluation.failed(design, evaluation.message)
        return Evaluation.failed(design, f"experiment {experiment.name}: {evaluation.message}")
    w = [e.weight for e, _ev in named]
    J_channels = np.sum([wi * np.asarray(ev.J_channels) for wi, (_e, ev) in zip(w, named, strict=True)], axis=0)
    eps = np.max([np.asarray(ev.epsilon_channels) for _e, ev in named], axis=0)
    r = np.concatenate([math.sqrt(wi) * np.asarray(ev.residual) for wi, (_e, ev) in zip(w, named, strict=True)])
    channels = np.concatenate([np.asarray(ev.residual_channels) for _e, ev in named])
    J = float(sum(wi * ev.J for wi, (_e, ev) in zip(w, named, strict=True)))
    plain = slope = None
    if any(ev.plain_residual is not None for _e, ev in named):     # a robust loss: r (sqrt(w) r_e) and dr'/dr
        plain = np.concatenate([math.sqrt(wi) * np.asarray(ev.differenced)
                                for wi, (_e, ev) in zip(w, named, strict=True)])
        slope = np.concatenate([np.ones_like(np.asarray(ev.residual, dtype=float)) if ev.residual_slope is None
                                else ev.residual_slope for _e, ev in named])
    epsilon = max(ev.epsilon for _e, ev in named)     # each experiment's: of its weighted channels
    return Evaluation(dict(design), True, J, tuple(J_channels), epsilon, tuple(eps), "", r, channels, plain, slope)


def design_key(design: dict) -> tuple:
    """A design as a dict key: its (name, value) pairs in name order."""
    return tuple(sorted((k, float(v)) for k, v in design.items()))


class ExperimentSet:
    """Engine-shaped (map(designs) -> Evaluations): each design flown in every experiment, stacked."""

    def __init__(self, engine, scenario: Scenario):
        self.engine, self.scenario = engine, scenario
        self.last: dict = {}        # design key -> {experiment: Evaluation} of the last map()
        self.known: dict = {}       # design key -> {experiment: Evaluation} flown elsewhere (remember)
        self.flown = 0              # flights sent to the engine by each()

    def remember(self, design: dict, per_experiment: dict) -> None:
        """`design`'s Evaluations in every experiment, already flown elsewhere (the identifiability
        report's flights): each() takes them instead of flying the design again."""
        self.known[design_key(design)] = per_experiment

    def describe(self) -> str:
        inner = self.engine.describe() if hasattr(self.engine, "describe") else "engine"
        return f"{len(self.scenario.experiments)} experiments on {inner}"

    @property
    def flights_per_case(self) -> int:
        return len(self.scenario.experiments)

    @property
    def workers(self) -> int:
        return getattr(self.engine, "workers", 1) or 1

    def each(self, designs: list[dict]) -> list[dict]:
        """Every design's Evaluation per experiment name (all sent to the engine together)."""
        experiments = self.scenario.experiments
        known = [self.known.get(design_key(design)) for design in designs]
        items = [((d, e.name), experiment_case(self.scenario, Case(design=design), e.name))
                 for d, design in enumerate(designs) if known[d] is None for e in experiments]
        results = dict(self.engine.stream(items)) if items else {}
        self.flown += len(items)
        return [known[d] or {e.name: results[(d, e.name)].evaluation for e in experiments} for d in range(len(designs))]

    def map(self, designs: list[dict]) -> list[Evaluation]:
        experiments = self.scenario.experiments
        return [stack(design, [(e, per[e.name]) for e in experiments])
                for design, per in zip(designs, self.each(designs), strict=True)]

    def stream(self, items: list, batch: int | None = None):
        """(key, CaseResult) of each (key, Case) of the top-level scenario: the case flown in every
        experiment (experiment_case; all sent to the engine together), its results stacked (stack)
        as soon as its last one is in. A case an experiment lost (status error) is an error (a
        study computes it again on resume). batch: cases that share their conditions, kept
        together (the engine's batch, one per experiment)."""
        experiments = self.scenario.experiments
        cases = {key: case for key, case in items}
        flights = [((key, e.name), experiment_case(self.scenario, case, e.name)) for key, case in items
                   for e in experiments]
        options = {}
        if batch is not None and "batch" in inspect.signature(self.engine.stream).parameters:
            options["batch"] = batch * len(experiments)
        arrived: dict = {}
        for (key, name), result in self.engine.stream(flights, **options):
            arrived.setdefault(key, {})[name] = result
            if len(arrived[key]) < len(experiments):
                continue
            per = arrived.pop(key)
            lost = next((r for r in per.values() if r.status == "error"), None)
            if lost is not None:
                yield key, lost
                continue
            yield key, CaseResult.of(stack(cases[key].design, [(e, per[e.name].evaluation) for e in experiments]))
