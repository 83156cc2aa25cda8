"""The work behind the CLI's commands: computing and file output, no printing.

Each job returns a summary dict; the CLI turns it into text. Progress goes
through callbacks.
"""

import math
import platform
from collections.abc import Callable
from contextlib import ExitStack
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from rv6dof.assembly import earth_of, with_defaults
from rv6dof.frames import STATE_NAMES

from .builds.package import fmu_sha256
from .builds.prepare import prepare_fmu
from .config.design import is_shared
from .config.experiments import FileReference
from .config.parameters import FREE_PARAMETERS
from .config.scenario import NAMED_STARTS, LinearConstraint, Scenario, start_problem
from .engines import make_engine
from .errors import InputError, shown
from .fmi.master import Trajectory
from .io.output_folder import OutputFolder
from .io.results import write_result
from .io.trajectories import flight_columns, write_trajectories_csv
from .matching.design_space import DesignSpace
from .matching.evaluation import Evaluation, Evaluator
from .matching.optimality import OPTIMALITY_DEFINITION
from .matching.residuals import by_channel, flight_views, shares_by_name, weighted_channel_views
from .matching.similarity import SimilarityGuess, guess_for
from .matching.status import RunStatus
from .paths import fmu_kind
from .report.drawing import Drawing, Figures
from .report.experiment_outputs import write_grid_residuals
from .report.figure import figure_title
from .report.html import identifiability_tables, write_run_report, write_study_report
from .report.plots import (
    CHANNEL_FILE,
    FLIGHT_FILE,
    HISTORY_FILE,
    MOTOR_FILE,
    channel_figure,
    flight_figure,
    history_figure,
    history_points,
    motor_figure,
)
from .studies.thrust import ThrustStudy, motor_component, thrust_study

if TYPE_CHECKING:
    from .studies.fit import Fit
    from .studies.sequential import SequentialStart

SINGLE_EXPERIMENT = "experiment"
"""The name of a single-experiment scenario's one experiment (its YAML and result.json name none)."""
MOTOR_LABELS = {"target": "target a_ref", "thrust": "with thrust", "no thrust": "motor off",
                "thrust applied": "thrust applied", "command": "thrust law command"}


def scenario_fmu(scenario: Scenario) -> Path:
    """The scenario's FMU, built first when it is the project's own and stale."""
    return prepare_fmu(scenario.fmu, scenario.source.name)


def fmu_record(fmu: Path) -> dict:
    """Which FMU flew (native, python or a given file), its path and sha256, for result.json."""
    return {"fmu": str(fmu), "fmu_kind": fmu_kind(fmu), "fmu_sha256": fmu_sha256(fmu)}


def versions() -> dict:
    import fmpy
    import pythonfmu
    import scipy

    from . import __version__
    return {"trajmatch": __version__, "python": platform.python_version(), "numpy": np.__version__,
            "scipy": scipy.__version__, "fmpy": fmpy.__version__, "pythonfmu": pythonfmu.__version__}


def _score(evaluation: Evaluation) -> dict:
    return {"ok": evaluation.ok, "message": evaluation.message, "J": evaluation.J,
            "J_channels": by_channel(evaluation.J_channels), "epsilon": evaluation.epsilon,
            "epsilon_channels": by_channel(evaluation.epsilon_channels)}


def _title(scenario: Scenario, out: OutputFolder) -> str:
    return figure_title(scenario.name, out.path)


@dataclass(frozen=True)
class Flights:
    """Designs flown once beside the target: their scores and states on the target's grid."""

    times: np.ndarray
    runs: dict          # "target" and each design's name -> states (n, 11)
    scores: dict        # design's name -> Evaluation
    flown: dict = field(default_factory=dict)
    """The same runs as flown: name -> Trajectory of every output recorded (in_output_order)."""

    def write(self, out: OutputFolder, labels: dict[str, str], scenario: Scenario, scored: str,
              figures: Figures) -> None:
        """The run's figures (shares of J and epsilon: the `scored` design's; altitudes over
        the scenario's round body, if any), drawn by `figures`, then trajectories.csv and the
        `scored` design's residuals.csv (report.experiment_outputs.write_grid_residuals)."""
        earth = scenario_earth(scenario)
        score = self.scores[scored]
        channels = weighted_channel_views(self.times, self.runs, scenario.objective.weights,
                                          score.J_channels, score.epsilon_channels)
        flight = flight_views(self.times, {k: flight_columns(v, earth) for k, v in self.runs.items()})
        if any(view.residuals for view in channels):    # a run flown beside the target
            title = _title(scenario, out)
            figures.draw(channel_figure, out.file(CHANNEL_FILE), channels, labels, title, scored)
            figures.draw(flight_figure, out.file(FLIGHT_FILE), flight, labels, title)
        write_trajectories_csv(out.file("trajectories.csv"), self.times, self.runs, earth=earth)
        if len(self.runs.get(scored, ())):
            write_grid_residuals(out.file("residuals.csv"), self.times, self.runs, scenario.objective.weights, scored)


def scenario_earth(scenario: Scenario):
    """The round Earth or body the scenario's reference flies over (None: flat)."""
    return earth_of(with_defaults(scenario.fmu_parameters(scenario.objective.reference)))


def in_output_order(trajectory: Trajectory | None, outputs: tuple[str, ...]) -> Trajectory:
    """The trajectory's columns in the FMU's order of its outputs (`outputs`), as fmpy records
    them; None (never flown): no rows of the states."""
    if trajectory is None:
        return Trajectory(STATE_NAMES, np.zeros(0), np.zeros((0, len(STATE_NAMES))))
    rank = {name: i for i, name in enumerate(outputs)}
    names = tuple(sorted(trajectory.names, key=lambda name: rank.get(name, len(rank))))
    if names == trajectory.names:
        return trajectory
    return Trajectory(names, trajectory.times, trajectory.values[:, [trajectory.names.index(n) for n in names]])


def _fly(evaluator: Evaluator, designs: dict[str, dict], flown: dict | None = None) -> Flights:
    """Fly each design once (or take flown[name] = (Evaluation, Trajectory))."""
    outputs = evaluator.session.outputs
    runs, scores = {"target": evaluator.target_states}, {}
    trajectories = {"target": in_output_order(evaluator.target, outputs)}
    for name, design in designs.items():
        if flown and name in flown and flown[name][0].design == design:
            scores[name], trajectory = flown[name]
        else:
            scores[name], trajectory = evaluator.evaluate_flown(design)
        runs[name] = trajectory.values if trajectory is not None else np.empty((0, 11))
        trajectories[name] = in_output_order(trajectory, outputs)
    return Flights(evaluator.target.times, runs, scores, trajectories)


def _thrust_flights(evaluator: Evaluator, name: str, design: dict, flown: dict) -> ThrustStudy | None:
    """With a motor: fly `design` with it and with its mode off (flown[name] gets the first)."""
    if motor_component(evaluator.scenario) is None:
        return None
    study = thrust_study(evaluator, design)
    flown[name] = (study.evaluation, study.trajectory(study.flight))
    return study


def _with_motor_off(flights: Flights, study: ThrustStudy | None) -> Flights:
    """The motor-off flight beside the others (CSV and plots: run no_thrust)."""
    if study is None:
        return flights
    off = study.trajectory(study.off_flight)
    return replace(flights, runs={**flights.runs, "no_thrust": off.values}, flown={**flights.flown, "no_thrust": off})


def _motor_summary(study: ThrustStudy | None) -> dict:
    """result.json's motor and thrust_comparison sections (none without a motor)."""
    return {} if study is None else {"motor": study.summary, "thrust_comparison": study.comparison}


def _draw_motor(out: OutputFolder, study: ThrustStudy | None, times, title: str, figures: Figures) -> None:
    """The motor's figure (none without a motor)."""
    if study is not None:
        figures.draw(motor_figure, out.file(MOTOR_FILE), times, study.series, MOTOR_LABELS, title)


def _write_sensitivity(out: OutputFolder, times, sensitivity) -> None:
    """sensitivity_trajectories.csv: every flight of the central differences."""
    write_trajectories_csv(out.file("sensitivity_trajectories.csv"), times, sensitivity.trajectories,
                           comments=(f"central differences, step {sensitivity.step:g} "
                                     "of each bound range: <parameter>+ / <parameter>-",))


def similarity_job(scenario: Scenario) -> dict:
    fmu = scenario_fmu(scenario)
    with Evaluator(scenario, fmu) as evaluator:
        space = DesignSpace.for_scenario(scenario)
        guess = guess_for(scenario, evaluator, space)
        evaluation = evaluator.evaluate(guess.design)
    return {"guess": guess, "evaluation": evaluation, "reference": scenario.design(scenario.objective.reference)}


def _write_report(out: OutputFolder, scenario: Scenario, command: str, summary: dict, designs: dict,
                  scores: dict, scored: str, facts=()) -> None:
    """report.html beside result.json: its numbers, the figures inlined."""
    weights = scenario.objective.weights
    write_run_report(out.staging, command=command, summary=summary, designs=designs, scores=scores,
                     scored=scored, weights=weights, shares=shares_by_name(summary["J_channels"], weights),
                     scenario=scenario.name, run=out.path.name, facts=facts,
                     figure_names=(CHANNEL_FILE, FLIGHT_FILE, HISTORY_FILE, MOTOR_FILE))


def experiment_scenario(scenario: Scenario, name: str) -> Scenario:
    """One experiment of a scenario with experiments as a scenario of its own: its start,
    environment and reference (a component: Scenario.for_experiment; a file: no reference
    component, and experiment.max_time_s the file's last used sample)."""
    experiment = scenario.experiment_named(name)
    if not experiment.from_file:
        return scenario.for_experiment(name)
    reference = experiment.reference
    assert isinstance(reference, FileReference)
    last = float(reference.times[reference.mask().any(axis=1)][-1])
    step = scenario.experiment.step
    flown = max(1, math.ceil(last / step - 1e-9)) * step        # the grid the fit flies it on
    return replace(scenario, initial_state=experiment.initial_state, environment=dict(experiment.environment),
                   objective=replace(scenario.objective, reference=""),
                   experiment=replace(scenario.experiment, max_time=flown), experiments=())


def export_ssp_job(scenario: Scenario, design: dict, path: Path) -> dict:
    """The matching experiment as an SSP 1.0 archive: reference and candidate as two
    components of the FMU, their parameters, and the experiment (stop: the reference's
    final time on the grid). Without a reference component (an experiment of a file
    reference: experiment_scenario) the candidate alone, to the file's last sample."""
    from .fmi.ssp import write_ssp  # the XML writer only for this command

    fmu = scenario_fmu(scenario)
    candidate = {scenario.objective.candidate: scenario.fmu_parameters(scenario.objective.candidate, design)}
    if not scenario.objective.reference:
        stop_time = scenario.experiment.max_time
        components = candidate
    else:
        with Evaluator(scenario, fmu) as evaluator:
            stop_time = float(evaluator.target.times[-1])
        components = {scenario.objective.reference: scenario.fmu_parameters(scenario.objective.reference),
                      **candidate}
    others = {name: c for name, c in scenario.components.items() if name not in components
              and any(name in (k.source, k.destination) for k in scenario.connections)}
    components.update({name: scenario.fmu_parameters(name) for name in others})
    parameter_set = write_ssp(path, fmu, components, start_time=0.0, stop_time=stop_time,
                              step_size=scenario.experiment.step,
                              component_fmus={n: c.fmu for n, c in others.items() if c.fmu is not None},
                              connections=_ssp_connections(scenario))
    return {"path": Path(path), "parameter_set": parameter_set, "stop_time": stop_time,
            "step_size": scenario.experiment.step, "components": list(components)}


def _ssp_connections(scenario: Scenario) -> list[tuple[str, str, str, str]]:
    """The connections in the master's order: those into the algebraic (fmu:) components in
    their topological order first, then the rest (a host transferring one by one follows it)."""
    from .config.connections import algebraic_order

    order = algebraic_order(scenario.connections,
                            [n for n, c in scenario.components.items() if not c.is_vehicle])
    rank = {name: i for i, name in enumerate(order)}
    ordered = sorted(scenario.connections, key=lambda c: rank.get(c.destination, len(rank)))
    return [(c.source, c.output, c.destination, c.input) for c in ordered]


@dataclass(frozen=True)
class RunRequest:
    """What `optimize` is asked beyond its scenario (the CLI's options, the API's keywords), one
    object for both kinds of scenario; None: the scenario's optimization section decides."""

    multistart: int = 0
    seed: int = 0
    workers: int | None = None          # None: optimization.workers
    start: str | dict | None = None     # a named start or a design; None: optimization.start
    engine: str = "auto"
    scheduler: str | None = None
    robust: int = 0                     # N dispersed cases of the robust design (0: none)
    robust_k: float = 0.0
    robust_check: int | None = None
    profile: str | None = None          # a fit's profile-likelihood parameter

    def workers_of(self, scenario: Scenario) -> int:
        return scenario.optimization.workers if self.workers is None else self.workers


@dataclass(frozen=True)
class Listeners:
    """Who is told as a run goes (None: nobody): each iteration, the similarity guess, each step of
    the plan, the summary before any file is written, the flown trajectories; should_stop() is
    polled between evaluations."""

    on_iteration: Callable | None = None
    on_guess: Callable | None = None
    on_step: Callable | None = None
    on_result: Callable | None = None
    on_flown: Callable | None = None
    should_stop: Callable | None = None


def optimize_job(scenario: Scenario, out: OutputFolder, request: RunRequest = RunRequest(),
                 listeners: Listeners = Listeners(), drawing: Drawing | None = None) -> dict:
    """optimize, one job for every scenario: the scenario as a list of experiments
    (Scenario.as_experiments; the short form is a list of one), the solver on their stacked
    residual (orchestrator.studies.fit.fit) from the start and `multistart` spread starts, with
    estimated sigmas the noise relaxation first; then what the problem allows: with one component
    reference, the weighting's channel factors, the identifiability report and flat fallback and
    the thrust study; for every scenario the Cramer-Rao bounds of each experiment and of all,
    fit quality, outliers, the profile (request.profile) and the robust design (request.robust).
    result.json first, then the trajectories, residuals, figures (drawn by `drawing`'s workers;
    None: in this process) and report.html.

    should_stop(): polled between evaluations; true ends the run with the best point so far
    (status "interrupted", and stopped_during names the step). A stop request seen before
    result.json is written, or while the outputs are written, is recorded there the same way,
    so its status and the exit code agree. on_result(summary) gets the summary before any output
    is written, so a failed write loses no numbers. on_flown(trajectories): told what the outputs
    show (no more flown for it): experiment -> {"target" (a component reference) or "measured"
    (a file's samples), "optimum", and for the short form "guess", "nominal" (with --robust) and
    "no_thrust" (with a motor)}: Trajectory."""
    from .studies.fit import RobustRequest

    problem = scenario.as_experiments()
    first = request.start or scenario.optimization.start
    start_error = start_problem(first, problem.experiments)
    if start_error:
        raise InputError(scenario.source.name, [f"start: {start_error}"])
    fmu = scenario_fmu(scenario)
    workers = request.workers_of(scenario)
    robust = RobustRequest(scenario.robustness_section(), request.robust, request.robust_k,
                           request.robust_check) if request.robust else None
    problem, starts, passes, sequential = _relaxed(problem, fmu, (first, request.multistart, request.seed),
                                                   request, listeners)
    solved = _solve(problem, fmu, starts, request, listeners, robust=robust, profile=request.profile)
    done = solved.fit
    if listeners.on_flown:
        listeners.on_flown({problem.experiments[0].name: solved.flights.flown} if solved.flights else solved.flown)
    summary = _fit_summary(problem, fmu, done, workers)
    if solved.flights is not None:
        summary.update(_single_summary(scenario, done, solved))
    elif solved.guess is not None:
        summary["similarity"] = _similarity_record(solved.guess)
    sequential = sequential or solved.sequential
    if sequential is not None:
        summary["sequential_start"] = sequential.record()
    summary.update(_outliers(problem, solved.flown, done.per_experiment, "optimum"))
    if passes:
        summary["noise_estimate"] = _noise_record(problem, passes)
    _record_stop(summary, done.stopped, listeners.should_stop)
    if listeners.on_result:
        listeners.on_result(summary)
    write_result(out.staging, summary)      # first: small, and the numbers whatever the files after it do
    if solved.flights is not None:
        _write_single_outputs(out, scenario, summary, solved, request.robust > 0, drawing)
    else:
        _write_experiment_outputs(out, problem, "optimize", summary, solved.flown, done.per_experiment, "optimum",
                                  history=done.result.history)
    if listeners.should_stop is not None and listeners.should_stop() and summary["status"] != "interrupted":
        summary.update(interrupted("writing the outputs", "every step had finished: "
                                   f"{summary['status']} ({summary['message']})"))
        write_result(out.staging, summary)
    return summary


def _relaxed(problem: Scenario, fmu, starts: tuple, request: RunRequest, listeners: Listeners):
    """(scenario, starts, passes, sequential start) after the noise relaxation where a file
    reference's sigmas are estimated (orchestrator.matching.noise): fit, the sigmas from its
    residuals, again, until they settle; the scenario and starts unchanged where none is."""
    from .matching import noise

    passes: list[dict] = []
    sequential = None
    while noise.estimating(problem):
        solved = _solve(problem, fmu, starts, request, listeners)
        done = solved.fit
        sequential = sequential or solved.sequential
        sigmas = _residual_sigmas(problem, solved.flown, done.per_experiment)
        change = noise.largest_change(_sigmas(problem), sigmas)
        passes.append({"J": done.result.best.J, "sigmas": sigmas, "change": change,
                       "evaluations": done.result.evaluations})
        problem = noise.with_sigmas(problem, sigmas)
        starts = [(f"noise pass {len(passes) + 1}", done.design)]  # type: ignore[assignment]
        if change <= noise.TOLERANCE or len(passes) >= noise.MAX_PASSES or done.result.status == "interrupted":
            break
    return problem, starts, passes, sequential


def _record_stop(summary: dict, stopped: str | None, should_stop) -> None:
    """A stop request in the summary: the step it ended, or (seen after every step) the bounds."""
    if stopped:
        summary.update(interrupted(stopped))
        if "robust" in summary:
            summary["robust"]["status"] = RunStatus.INTERRUPTED
    elif should_stop is not None and should_stop():
        summary.update(interrupted("the Cramer-Rao bounds", "every step had finished: "
                                   f"{summary['status']} ({summary['message']})"))


def interrupted(step: str, note: str = "the best point so far is the result") -> dict:
    """result.json's status, message and stopped_during for a run a stop signal ended in `step`."""
    return {"status": RunStatus.INTERRUPTED, "stopped_during": step,
            "message": f"interrupted (stop signal) during {step}; {note}"}


def _write_single_outputs(out: OutputFolder, scenario: Scenario, summary: dict, solved, robust: bool,
                          drawing: Drawing | None) -> None:
    """The short form's outputs: the target, guess, optimum (and nominal, motor-off) flights'
    figures and trajectories.csv, J's history, the motor, the identifiability report's flights,
    then report.html."""
    flights, study, times = solved.flights, solved.study, solved.flights.times
    with Figures(drawing) as figures:
        flights.write(out, {"target": "full weight (target)", "guess": "similarity guess",
                            "nominal": "nominal optimum", "optimum": "robust optimum" if robust else "optimum",
                            "no_thrust": "optimum, motor off"}, scenario, "optimum", figures)
        figures.draw(history_figure, out.file(HISTORY_FILE), history_points(solved.fit.result.history),
                     scenario.objective.weights, _title(scenario, out))
        _draw_motor(out, study, times, _title(scenario, out), figures)
        if solved.fit.stage is not None:
            _write_sensitivity(out, times, solved.fit.stage.report.sensitivity)
    _write_report(out, scenario, "optimize", summary,
                  {"full weight": summary["reference"], "similarity guess": summary["initial_guess"],
                   "optimum": summary["parameters"]},
                  {"full weight": (0.0, 0.0), "similarity guess": (summary["J_initial"], summary["epsilon_initial"]),
                   "optimum": (summary["J"], summary["epsilon"])}, "optimum",
                  [("weighting", summary["weighting"]["description"]),
                   ("iterations", str(summary["iterations"])), ("wall time", f"{summary['wall_time_s']:.1f} s")])


def optimize_engine_kind(engine: str, workers: int, scheduler: str | None) -> str:
    """The engine of parallel gradients (auto: threads, or a pool when an FMU runs Python;
    Dask local or --scheduler); serial on one worker."""
    if engine == "dask" and (workers > 1 or scheduler):
        return "dask"
    return engine if workers > 1 else "serial"


def _with_static_margin(space: DesignSpace, margin: float | None, guess: SimilarityGuess | None) -> DesignSpace:
    """Add x_cm >= x_cp(bottom of the window) + margin L when the scenario asks for it (and its
    reference components' x_cp is known: guess)."""
    if margin is None or guess is None or "x_cm" not in space.free:
        return space
    floor = guess.x_cp_low + margin * guess.vehicle_length
    constraint = LinearConstraint("static_margin_min", {"x_cm": 1.0}, floor, None)
    return replace(space, constraints=space.constraints + (constraint,))


def design_values(design: dict, scenario: Scenario) -> dict:
    """result.json's parameters: the named design parameters present and every free one."""
    names = [k for k in FREE_PARAMETERS if k in design] + [k for k in scenario.optimization.free
                                                           if k not in FREE_PARAMETERS and k in design]
    return {k: design[k] for k in names}


def optimality_record(best, scenario: Scenario) -> dict:
    """result.json's optimality: the convergence test's numbers at the best local optimum
    (orchestrator.matching.optimality)."""
    return {"measure": best.optimality, "tolerance": best.optimality_tolerance,
            "predicted_gain": best.predicted_gain, "gain_tolerance": best.gain_tolerance,
            "gain_scale": best.gain_scale, "method": best.method, "jacobian": scenario.optimization.jacobian,
            "definition": OPTIMALITY_DEFINITION}


def identify_job(scenario: Scenario, design: dict, out: OutputFolder | None = None,
                 should_stop=None) -> dict:
    """identify, one job for every scenario (as a list of experiments): at `design` the
    Cramer-Rao bounds of every experiment alone and of all together, and the correlations, by
    the fit's own rule (orchestrator.studies.fit.information: central differences, 2 n + 1
    designs flown in every experiment); with one component reference also its identifiability
    report (sensitivities, flat directions: studies.identification), whose flights the bounds
    reuse. status "complete", "failed" (a flight of the differences failed: message), or
    "interrupted" when should_stop() is true once they are flown (the report is whole: its
    flights are few and not split), so identifiability.json and the exit code agree."""
    from .matching.experiments import ExperimentSet, case_evaluator
    from .report.experiment_outputs import identify_tables
    from .studies.fit import InformationUnavailable, information, remember_report
    from .studies.identification import design_factors, identify, report_summary

    problem = scenario.as_experiments()
    fmu = scenario_fmu(scenario)
    space = DesignSpace.for_scenario(problem)
    values = {k: design.get(k, problem.free_value(k)) for k in space.free}
    centre = {**space.fixed, **design, **values}
    status, message, cramer_rao, single = "complete", "", {}, {}
    with ExitStack() as stack:
        evaluator = stack.enter_context(case_evaluator(problem, fmu))
        engine = stack.enter_context(make_engine("serial", problem, fmu, evaluator=evaluator))
        experiments = ExperimentSet(engine, problem)
        one = _one_component(problem, evaluator)
        if one is not None:
            report = identify(one, space, centre, design_factors(scenario, one, design))
            remember_report(experiments, report.sensitivity)
            single = {"identifiability": report_summary(report, None, _guess(problem, evaluator)),
                      "weighting": {"normalise": scenario.objective.weighting.normalise,
                                    "cost": scenario.objective.weighting.cost},
                      "reference": scenario.design(scenario.objective.reference)}
            if out is not None:
                _write_sensitivity(out, one.target.times, report.sensitivity)
        try:
            info = information(problem, experiments, space, centre)
            assert info.fisher is not None
            eigenvalues = np.linalg.eigvalsh(info.fisher)
            cramer_rao = {"bounds": info.crlb, "correlation": info.correlation, "noise": info.noise,
                          "trajectories": info.flights, "eigenvalues": eigenvalues.tolist(),
                          "condition_number": float(eigenvalues[-1] / eigenvalues[0]) if eigenvalues[0] > 0
                          else math.inf, **_fit_diagnostics(info)}
        except (InformationUnavailable, np.linalg.LinAlgError) as error:
            status, message = "failed", f"no Cramer-Rao bounds: {error}"
            cramer_rao = {"unavailable": message}
    summary = {"status": status, "message": message, "design": design, "parameters": values,
               "reference": fit_references(problem), "cramer_rao": cramer_rao, **single, **fmu_record(fmu),
               "config_sha256": scenario.sha256, "config": str(scenario.source), "versions": versions()}
    return _identified(scenario, summary, out, should_stop, identifiability_tables if single else identify_tables)


def _identified(scenario: Scenario, summary: dict, out: OutputFolder | None, should_stop, tables) -> dict:
    """identify's ending, either kind: interrupted if a stop arrived meanwhile (the report was
    completed first), then identifiability.json and report.html (tables(summary)) when `out`."""
    if should_stop is not None and should_stop():
        summary.update(status="interrupted", message="a stop signal arrived; the report was completed first")
    if out is not None:
        out.write_json("identifiability.json", summary)
        write_study_report(out.staging, command="identify", scenario=scenario.name, summary=summary,
                           tables=tables(summary), figure_names=(), run=out.path.name)
    return summary


def rank_flights_job(scenario: Scenario, design: dict, out: OutputFolder | None = None, should_stop=None) -> dict:
    """The scenario's flight_design: candidate flights ranked at `design` by how much each would shrink
    the chosen parameters' Cramer-Rao bounds (orchestrator.studies.flight_design); status "complete",
    "failed" (the scenario's own bounds could not be computed: message) or "interrupted" as identify_job;
    flight_design.json and report.html when `out`."""
    from .matching.experiments import case_evaluator
    from .report.text import flight_ranking_rows
    from .studies.fit import InformationUnavailable
    from .studies.flight_design import rank_flights, with_candidates

    if scenario.flight_design is None:
        raise InputError(scenario.source.name, ["flight_design: missing (the candidate flights to rank: "
                                                "docs/matching.md, \"Experiment design\")"])
    fmu = scenario_fmu(scenario)
    everything = with_candidates(scenario)
    status, message, ranking = "complete", "", {}
    with ExitStack() as stack:
        evaluator = stack.enter_context(case_evaluator(everything, fmu))
        engine = stack.enter_context(make_engine("serial", everything, fmu, evaluator=evaluator))
        try:
            ranking = rank_flights(scenario, engine, design)
        except (InformationUnavailable, np.linalg.LinAlgError) as error:
            status, message = "failed", f"no ranking: the scenario's own bounds: {error}"
    summary = {"status": status, "message": message, **ranking, "reference": fit_references(scenario.as_experiments()),
               **fmu_record(fmu), "config_sha256": scenario.sha256, "config": str(scenario.source),
               "versions": versions()}
    if should_stop is not None and should_stop():
        summary.update(status="interrupted", message="a stop signal arrived; the ranking was completed first")
    if out is not None:
        out.write_json("flight_design.json", summary)
        header, rows = flight_ranking_rows(summary) if ranking else ([], [])
        tables = [{"id": "flights", "caption": f"Candidate flights, {summary.get('criterion', '')}-optimal: "
                   "the chosen parameters' Cramer-Rao bounds with each added", "header": header, "rows": rows}]
        write_study_report(out.staging, command="rank-flights", scenario=scenario.name,
                           summary={**summary, "notes": [message] if message else []},
                           tables=tables if ranking else [], figure_names=(), run=out.path.name)
    return summary


def named_start_problem(start) -> str | None:
    """Why `start` is not None (the scenario's) or one of NAMED_STARTS, or None."""
    if start is None or (isinstance(start, str) and start in NAMED_STARTS):
        return None
    return f"{shown(start)}: must be {' or '.join(NAMED_STARTS)}"


@dataclass(frozen=True)
class _Solved:
    """One solve of optimize (_solve): the fit, each experiment's flights for the outputs
    (fit_flights), the sequential start, the similarity guess, and for the short form its
    flights beside the target (Flights) and the thrust study."""

    fit: "Fit"
    flown: dict
    sequential: "SequentialStart | None" = None
    guess: SimilarityGuess | None = None
    flights: Flights | None = None
    study: ThrustStudy | None = None


def _solve(scenario: Scenario, fmu, starts, request: RunRequest, listeners: Listeners, robust=None,
           profile: str | None = None) -> _Solved:
    """One fit of `scenario` (a list of experiments; its engine made for it: its sigmas are in every
    worker's evaluator). starts: a list of (label, design), or (first, multistart, seed) for the
    named or given start and the spread starts; the first of these one experiment at a time first
    where studies.sequential applies. With one component reference (the short form, or a list of
    one) the stages of studies.fit.Stages apply and its flights are flown for the outputs."""
    from .matching.experiments import case_evaluator
    from .studies.fit import Stages, fit
    from .studies.identification import identification_stage
    from .studies.sequential import applies, sequential_start

    config = scenario.optimization
    sequential = None
    with ExitStack() as stack:
        evaluator = stack.enter_context(case_evaluator(scenario, fmu))
        guess = _guess(scenario, evaluator)
        if guess is not None and listeners.on_guess and isinstance(starts, tuple):
            listeners.on_guess(guess)
        space = _with_static_margin(DesignSpace.for_scenario(scenario), config.static_margin_min, guess)
        workers = request.workers_of(scenario)
        runner = stack.enter_context(make_engine(optimize_engine_kind(request.engine, workers, request.scheduler),
                                                 scenario, fmu, workers=workers, scheduler=request.scheduler,
                                                 evaluator=evaluator))
        if isinstance(starts, tuple):
            first = starts[0]
            starts = _fit_starts(scenario, space, guess, *starts)
            if applies(scenario, first):
                sequential = sequential_start(scenario, runner, starts[0][1], on_iteration=listeners.on_iteration,
                                              should_stop=listeners.should_stop)
                starts = [(f"sequential from {starts[0][0]}", sequential.design), *starts[1:]]
        one = _one_component(scenario, evaluator)
        stages = Stages(on_step=listeners.on_step)
        if one is not None:
            def identification(result, factors, engine):
                assert guess is not None
                return identification_stage(one, space, engine, guess, result.best.design, factors,
                                            fallback=config.flat_fallback, cost=result.best.cost,
                                            should_stop=listeners.should_stop)
            times = one.target.times
            stages = Stages((one.target_states, float(times[-1] - times[0])),
                            identification if guess is not None else None, listeners.on_step)
        done = fit(scenario, runner, starts, space=space, stages=stages, on_iteration=listeners.on_iteration,
                   should_stop=listeners.should_stop, robust=robust, profile_of=profile)
        flown = fit_flights(scenario, evaluator, done.design)
        if one is None or guess is None:
            return _Solved(done, flown, sequential, guess)
        pairs = {} if done.stage is None else {"optimum": done.stage.centre, "nominal": done.stage.centre}
        study = _thrust_flights(one, "optimum", done.design, pairs)
        designs = {"guess": guess.design, **({"nominal": done.nominal_design} if done.robust else {}),
                   "optimum": done.design}
        flights = _with_motor_off(_fly(one, designs, pairs), study)
        return _Solved(done, flown, sequential, guess, flights, study)


def _one_component(scenario: Scenario, evaluator):
    """The evaluator of the scenario's one experiment when its reference is a component (the
    short form, or a list of one), else None."""
    if len(scenario.experiments) != 1 or scenario.experiments[0].from_file:
        return None
    return evaluator.evaluators[scenario.experiments[0].name]


def _guess(scenario: Scenario, evaluator) -> SimilarityGuess | None:
    """The similarity guess from the first experiment's reference component, when every
    experiment's reference is one (a file's mass properties are unknown), else None."""
    if any(e.from_file for e in scenario.experiments):
        return None
    name = scenario.experiments[0].name
    single = scenario.for_experiment(name)
    return guess_for(single, evaluator.evaluators[name], DesignSpace.for_scenario(single))


def _fit_starts(scenario: Scenario, space: DesignSpace, guess: SimilarityGuess | None, first, multistart: int,
                seed: int) -> list:
    """A fit's starts: the similarity guess (every free parameter it sets none of at its box
    centre or, per experiment, its own value), the box centre or a given design, then
    `multistart` spread starts."""
    if first == "similarity":
        assert guess is not None        # every reference is a component (start_problem)
        design = {**space.to_design(np.full(len(space.free), 0.5)), **guess.design}
        design.update({k: scenario.free_value(k) for k in space.free if not is_shared(k)})
        starts = [("similarity", design)]
    elif first == "box_centre":
        starts = [("box centre", space.to_design(np.full(len(space.free), 0.5)))]
    else:
        starts = [("given start", {**space.fixed, **first})]
    return starts + [(f"spread {i + 1}", space.to_design(z))
                     for i, z in enumerate(space.spread_starts(multistart, seed))]


def _similarity_record(guess: SimilarityGuess) -> dict:
    """result.json's similarity: the rules that set the guess, the ratios, the window's bottom."""
    return {"rules": [vars(r) for r in guess.rules],
            "ratios": [{**vars(r), "matched": r.matched} for r in guess.ratios],
            "x_cp_low_m": guess.x_cp_low, "low_altitude_m": guess.low_altitude_m}


def _single_summary(scenario: Scenario, done, solved: _Solved) -> dict:
    """result.json's additions for one component reference: the scores of the flights beside the
    target (J_initial at the guess), its reference design, the similarity record, the weighting,
    the identifiability report and flat fallback, the motor."""
    from .matching.weighting import describe
    from .studies.identification import report_summary

    assert solved.flights is not None and solved.guess is not None
    scores, guess, weighted = solved.flights.scores, solved.guess, done.weighted
    optimum, start = scores["optimum"], scores["guess"]
    weighting = scenario.objective.weighting
    summary: dict = {
        "J": optimum.J, "J_initial": start.J, "epsilon_initial": start.epsilon, "epsilon": optimum.epsilon,
        "epsilon_channels": by_channel(optimum.epsilon_channels), "J_channels": by_channel(optimum.J_channels),
        "parameters": design_values(done.design, scenario),
        "initial_guess": design_values(guess.design, scenario),
        "reference": scenario.design(scenario.objective.reference),
        "similarity": _similarity_record(guess),
        "weighting": {"normalise": weighting.normalise, "cost": weighting.cost, "description": describe(weighting)},
        "flat_fallback": scenario.optimization.flat_fallback,
        "cost": done.result.best.cost,
        "channel_factors": None if weighted.factors is None else list(weighted.factors),
        "optimizer_optimum": weighted.result.best.design,
        **_motor_summary(solved.study),
    }
    if weighted.passes:
        summary["output_error"] = {"passes": len(weighted.passes), "converged": weighted.converged,
                                   "R": [list(p.R) for p in weighted.passes],
                                   "R_change": [p.change for p in weighted.passes],
                                   "J": [p.result.best.J for p in weighted.passes],
                                   "cost": [p.result.best.cost for p in weighted.passes]}
    stage = done.stage
    if stage is None:
        summary["identifiability"] = {"skipped": "no report: " + ("the run was stopped first"
                                                                 if done.stopped == "the fit"
                                                                 else "no candidate could be scored")}
        return summary
    fallback = stage.fallback
    if done.robust is None and fallback.result is not None:
        summary["active_bounds"] = list(fallback.result.best.active)
    summary["active_bounds"] = list(summary.get("active_bounds", done.result.best.active)) + \
        [f"{p} = similarity value (flat)" for p in fallback.parameters]
    summary["identifiability"] = report_summary(stage.report, fallback, guess)
    summary["evaluations_total"] = (weighted.evaluations + stage.report.sensitivity.flown + done.bounds_flown
                                    + (fallback.result.evaluations if fallback.result else 0)
                                    + (done.robust.settings["trajectories"] if done.robust else 0)
                                    + (done.robust.comparison["trajectories"]
                                       if done.robust and done.robust.comparison else 0))
    return summary


def _sigmas(scenario: Scenario) -> dict:
    """experiment -> its file reference's channel sigmas (SI)."""
    return {e.name: tuple(c.sigma for c in e.reference.channels) for e in scenario.experiments
            if isinstance(e.reference, FileReference)}


def _residual_sigmas(scenario: Scenario, flown: dict, per_experiment: dict) -> dict:
    """Each file reference's sigmas from the fit's residuals (matching.noise.residual_sigmas)."""
    from .matching.experiments import fitted_samples
    from .matching.noise import residual_sigmas

    return {e.name: residual_sigmas(e.reference, fitted_samples(e.reference, flown[e.name]["optimum"],
                                                                per_experiment[e.name].design))
            for e in scenario.experiments if isinstance(e.reference, FileReference)}


def _noise_record(scenario: Scenario, passes: list[dict]) -> dict:
    """result.json's noise_estimate: each estimated channel's sigma (SI and its declared unit) and
    each pass of the relaxation."""
    from .io.telemetry import UNITS
    from .matching.noise import TOLERANCE

    estimated = {}
    for e in scenario.experiments:
        if isinstance(e.reference, FileReference):
            estimated[e.name] = {c.output: {"sigma_si": c.sigma, "sigma": c.sigma / UNITS[c.unit][1], "unit": c.unit}
                                 for c in e.reference.channels if c.estimated}
    return {"sigmas": estimated, "passes": passes, "converged": passes[-1]["change"] <= TOLERANCE,
            "method": "output-error relaxation: sigma_c^2 = mean of the squared residuals at each pass's fit"}


EXPERIMENT_LABELS = {"measured": "measured", "optimum": "fit", "candidate": "candidate",
                     "target": "reference component"}


def _write_experiment_outputs(out: OutputFolder, scenario: Scenario, command: str, summary: dict, flown: dict,
                              evaluations: dict, run: str, drawing: Drawing | None = None, history=None) -> None:
    """Every experiment's trajectories, residuals and figure, J's history (a fit's: `history`,
    the solver's), then report.html (orchestrator.report.experiment_outputs)."""
    from .report.experiment_outputs import write_experiment_outputs, write_experiment_report

    with Figures(drawing) as figures:
        write_experiment_outputs(out, scenario, flown, evaluations, run, EXPERIMENT_LABELS, figures)
        if history:
            figures.draw(history_figure, out.file(HISTORY_FILE), history_points(history), scenario.objective.weights,
                         _title(scenario, out))
    write_experiment_report(out, scenario, command, summary,
                            ((HISTORY_FILE, "J at each iteration of the solver"),) if history else ())


def fit_flights(scenario: Scenario, evaluator, design: dict, run: str = "optimum") -> dict:
    """experiment -> {"target" (a component reference's recorded flight) or "measured" (a file's
    samples: its times, each channel in SI, nan where a cell is missing), "optimum": the
    candidate at `design`}: Trajectories. The optimum is flown once more per experiment, here:
    the fit's engine keeps the scores of its flights, not their trajectories."""
    evaluator.use_nominal()
    flown = {}
    for e in scenario.experiments:
        one = evaluator.evaluators[e.name]
        outputs = one.session.outputs
        if e.from_file:
            reference = e.reference
            runs = {"measured": Trajectory(tuple(c.output for c in reference.channels), reference.times,
                                           reference.values)}
        else:
            runs = {"target": in_output_order(one.target, outputs)}
        values = scenario.fmu_design(design, e.name)     # as the engine's case flies it
        flies = bool(np.isfinite(list(values.values())).all())  # else never flown (as Evaluator's rule)
        runs[run] = in_output_order(one.fly(values)[0] if flies else None, outputs)
        flown[e.name] = runs
    return flown


def reference_name(reference) -> str:
    """An experiment's reference for result.json: the component, or the file's path."""
    return reference if isinstance(reference, str) else str(reference.path)


def fit_references(scenario: Scenario) -> dict:
    """result.json's reference of a fit: each experiment's reference component's design, or its
    file's path."""
    return {e.name: reference_name(e.reference) if e.from_file else scenario.design(e.reference)
            for e in scenario.experiments}


def _cramer_rao(done) -> dict:
    """result.json's cramer_rao: the bounds (all experiments and each alone), or why there are none."""
    info = done.information
    if info is not None:
        return {"bounds": info.crlb, "correlation": info.correlation, "noise": info.noise,
                "trajectories": info.flights, **_fit_diagnostics(info)}
    if done.information_problem:
        reason = done.information_problem
    elif done.result.status == "interrupted":
        reason = "no Cramer-Rao bounds: the fit was stopped first"
    else:
        failed = next((f"experiment {n}: {e.message}" for n, e in done.per_experiment.items() if not e.ok),
                      done.result.message)
        reason = f"no Cramer-Rao bounds: the fit's design could not be flown ({failed})"
    return {"unavailable": reason}


def _outliers(scenario: Scenario, flown: dict, per_experiment: dict, run: str) -> dict:
    """result.json's outliers: each file reference's samples beyond OUTLIER_SIGMA at the design
    flown as `run` (matching.experiments.outliers); {} without a file reference or a flight."""
    from .matching.experiments import fitted_samples, outliers

    found = {}
    for e in scenario.experiments:
        flight = flown.get(e.name, {}).get(run)
        if isinstance(e.reference, FileReference) and flight is not None and len(flight.times):
            samples = fitted_samples(e.reference, flight, per_experiment[e.name].design)
            found[e.name] = outliers(e.reference, samples)
    return {"outliers": found} if found else {}


def _fit_diagnostics(info) -> dict:
    """cramer_rao's residual diagnostics (orchestrator.matching.diagnostics): the bounds corrected
    for coloured residuals (None without a file reference: a component reference's noise is the
    stated one, white), each experiment's channels' whiteness, the well-determined
    combinations (orchestrator.matching.combinations) and the whiteness warnings."""
    if info.diagnostics is None:
        return {}
    return {"corrected_bounds": info.corrected,
            "residual_diagnostics": {name: {c: d.to_dict() for c, d in channels.items()}
                                     for name, channels in info.diagnostics.items()},
            "combinations": info.combinations, "warnings": list(info.warnings)}


def _fit_quality(scenario: Scenario, per_experiment: dict, parameters: int) -> dict | None:
    """Chi-square per degree of freedom of a fit whose every reference states its noise: a file's
    channel sigmas, or objective.noise for every weighted channel of a component reference
    (each experiment's residual whitened as for its Cramer-Rao bounds, studies.fit.whitening,
    unweighted, summed; orchestrator.matching.fit_quality). None where a noise is not stated."""
    from .matching.experiments import OUTLIER_SIGMA
    from .matching.fit_quality import fit_quality
    from .matching.loss import plain_residual
    from .studies.fit import whitening

    chi_square, samples, excluded, losses = 0.0, 0, 0, set()
    for name, evaluation in per_experiment.items():
        if not evaluation.ok or evaluation.residual is None:
            return None
        whiten, noise = whitening(scenario, name, evaluation)
        if any(source == "estimated" for _sigma, source in noise.values()):
            return None
        whitened = whiten * evaluation.residual
        reference = scenario.experiment_named(name).reference
        if isinstance(reference, FileReference) and reference.loss.robust:
            # a robust fit keeps its outliers in the data: judge it by the samples it fits
            plain = plain_residual(reference.loss, whitened)
            inside = np.abs(plain) <= OUTLIER_SIGMA
            whitened, excluded = plain[inside], excluded + int(np.count_nonzero(~inside))
            losses.add(f"{reference.loss.kind} ({reference.loss.scale:g} sigma)")
        chi_square += float(np.sum(whitened ** 2))
        samples += len(whitened)
    quality = fit_quality(chi_square, samples, parameters)
    if losses:
        quality.update(loss=", ".join(sorted(losses)), outliers_excluded=excluded, outlier_sigma=OUTLIER_SIGMA)
    return quality


def experiment_scores(scenario: Scenario, per_experiment: dict) -> dict:
    """result.json's experiments: each one's weight, J, epsilon (and per channel), reference."""
    return {name: {"weight": scenario.experiment_named(name).weight, "J": e.J, "epsilon": e.epsilon,
                   "J_channels": by_channel(e.J_channels), "epsilon_channels": by_channel(e.epsilon_channels),
                   "reference": reference_name(scenario.experiment_named(name).reference),
                   **({} if e.ok else {"message": e.message})}
            for name, e in per_experiment.items()}


def simulate_job(scenario: Scenario, design: dict, out: OutputFolder | None, drawing: Drawing | None = None,
                 on_flown=None) -> dict:
    """simulate, one job for every scenario: the design flown in every experiment of the scenario
    as a list of experiments (the short form a list of one) against its reference (a component
    flown beside it, or a file's samples), scored as a fit scores it; with one component
    reference also its motor-off flight (with a motor) and the short form's figures. result.json,
    trajectories, residuals, figures (drawn by `drawing`'s workers; None: in this process) and
    report.html when `out` (None: nothing written). on_flown(trajectories): what was flown,
    experiment -> {"target" or "measured", "candidate" (and "no_thrust")}: Trajectory."""
    from .matching.cases import Case
    from .matching.experiments import case_evaluator, stack

    problem = scenario.as_experiments()
    fmu = scenario_fmu(scenario)
    flights, study = None, None
    with case_evaluator(problem, fmu) as evaluator:
        one = _one_component(problem, evaluator)
        if one is not None:
            pairs: dict = {}
            study = _thrust_flights(one, "candidate", design, pairs)
            flights = _with_motor_off(_fly(one, {"candidate": design}, pairs), study)
            per = {problem.experiments[0].name: flights.scores["candidate"]}
            flown = {problem.experiments[0].name: flights.flown}
        else:
            per = {e.name: evaluator.evaluate_case(Case(design=problem.experiment_design(design, e.name),
                                                        experiment=e.name)).evaluation
                   for e in problem.experiments}
            flown = fit_flights(problem, evaluator, design, "candidate")
    if on_flown:
        on_flown(flown)
    total = stack(design, [(e, per[e.name]) for e in problem.experiments])
    summary = {"status": RunStatus.OK if total.ok else RunStatus.FAILED, "message": total.message, "design": design,
               "ok": total.ok, "J": total.J, "epsilon": total.epsilon,
               "J_channels": by_channel(total.J_channels), "epsilon_channels": by_channel(total.epsilon_channels),
               "parameters": {k: design[k] for k in design if k in problem.optimization.free or k in FREE_PARAMETERS},
               "reference": fit_references(problem), "experiments": experiment_scores(problem, per),
               "fit_quality": _fit_quality(problem, per, 0) if total.ok else None,
               **_outliers(problem, flown, per, "candidate"),
               **fmu_record(fmu), "config_sha256": scenario.sha256, "config": str(scenario.source),
               "versions": versions()}
    if flights is not None:
        summary.update(reference=scenario.design(scenario.objective.reference), **_motor_summary(study))
    if out is None:
        return summary
    write_result(out.staging, summary)       # first: small, and the numbers whatever the files after it do
    if flights is None:
        _write_experiment_outputs(out, problem, "simulate", summary, flown, per, "candidate", drawing)
        return summary
    with Figures(drawing) as figures:
        flights.write(out, {"target": "target (reference)", "candidate": "candidate",
                            "no_thrust": "candidate, motor off"}, scenario, "candidate", figures)
        _draw_motor(out, study, flights.times, _title(scenario, out), figures)
    _write_report(out, scenario, "simulate", summary, {"full weight": summary["reference"], "candidate": design},
                  {"full weight": (0.0, 0.0), "candidate": (summary["J"], summary["epsilon"])}, "candidate")
    return summary


def _fit_summary(scenario: Scenario, fmu, done, workers) -> dict:
    """result.json of a fit: the optimize form's scores of the experiments' flights at the fit
    (J_channels = sum_e w_e J_e,c as J = sum_e w_e J_e; epsilon and epsilon_channels the largest
    over the experiments: epsilon of the weighted channels, as each experiment's), each
    experiment's own, the Cramer-Rao bounds."""
    from .matching.experiments import stack

    result, best, design = done.result, done.result.best, done.design
    first = done.robust.nominal.best if done.robust else best      # where the fit started
    free = scenario.optimization.free
    total = stack(design, [(e, done.per_experiment[e.name]) for e in scenario.experiments])
    return {
        "status": result.status, "message": result.message, "J": best.J, "J_start": first.J_start,
        "epsilon": max(e.epsilon for e in done.per_experiment.values()) if total.ok else total.epsilon,
        "J_channels": by_channel(total.J_channels),
        "epsilon_channels": by_channel(total.epsilon_channels),
        "parameters": {k: design[k] for k in free},
        "initial_guess": {k: first.start_design[k] for k in free},
        "reference": fit_references(scenario),
        "experiments": experiment_scores(scenario, done.per_experiment),
        "optimality": optimality_record(best, scenario),
        "active_bounds": best.active, "iterations": best.iterations, "evaluations": result.evaluations,
        "cramer_rao": _cramer_rao(done),
        "fit_quality": _fit_quality(scenario, done.robust.per_experiment if done.robust else done.per_experiment,
                                    len(free)),     # of the estimate: with --robust, the fit before it
        "local_optima": [{"start": o.start, "status": o.status, "message": o.message, "J": o.J,
                          "J_start": o.J_start, "start_design": o.start_design, "design": o.design,
                          "iterations": o.iterations, "evaluations": o.evaluations,
                          "active": o.active, "optimality": o.optimality} for o in result.local_optima],
        "history": [{"start": h.start, "iteration": h.iteration, "J": h.J, "design": h.design,
                     "evaluations": h.evaluations, "elapsed_s": h.elapsed_s} for h in result.history],
        "wall_time_s": done.wall_time_s, "workers": workers, **fmu_record(fmu),
        "config_sha256": scenario.sha256, "config": str(scenario.source), "versions": versions(),
        **({"robust": _robust_fit_summary(done.robust, free)} if done.robust else {}),
        **_fit_profile(done),
    }


def _fit_profile(done) -> dict:
    """result.json's profile, when one was asked for (studies.fit.profile), or {unavailable: why}."""
    return {} if done.profile is None else {"profile": done.profile}


def _robust_fit_summary(robust, free) -> dict:
    """result.json's robust: the robust design's settings, run, both optima and their comparison."""
    result = robust.result
    return {**robust.settings, "status": result.status, "iterations": result.best.iterations,
            "evaluations": result.evaluations, "J_nominal_fit": robust.nominal.best.J,
            "nominal_optimum": {k: robust.nominal.best.design[k] for k in free},
            "robust_optimum": {k: result.best.design[k] for k in free},
            "comparison": robust.comparison, "wall_time_s": result.wall_time_s}
