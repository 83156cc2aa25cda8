"""optimize, one job for every scenario (optimize_job): the scenario as a list of experiments (the
short form a list of one), the solver on the stacked residual (orchestrator.studies.fit.fit) and
what the problem allows after it.
"""

from contextlib import ExitStack
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from ..config.design import is_shared
from ..config.experiments import FileReference
from ..config.scenario import LinearConstraint, Scenario, start_problem
from ..engines import make_engine
from ..errors import InputError
from ..io.output_folder import OutputFolder
from ..io.results import write_result
from ..matching.design_space import DesignSpace
from ..matching.residuals import by_channel
from ..matching.similarity import SimilarityGuess
from ..matching.status import RunStatus
from ..report.drawing import Drawing, Figures
from ..report.plots import (
    HISTORY_FILE,
    history_figure,
    history_points,
)
from ..studies.thrust import ThrustStudy
from .common import (
    Listeners,
    RunRequest,
    design_values,
    experiment_scores,
    fit_references,
    fmu_record,
    interrupted,
    one_component,
    optimality_record,
    optimize_engine_kind,
    scenario_fmu,
    similarity_guess,
    versions,
)
from .flights import (
    Flights,
    draw_motor,
    fit_flights,
    fly,
    motor_summary,
    run_title,
    write_experiment_files,
    write_report_page,
    write_sensitivity,
)
from .scores import cramer_rao_record, fit_quality_record, outlier_record

if TYPE_CHECKING:
    from ..studies.fit import Fit
    from ..studies.sequential import SequentialStart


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
    from ..studies.fit import RobustRequest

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
    summary.update(outlier_record(problem, solved.flown, done.per_experiment, "optimum"))
    if passes:
        summary["noise_estimate"] = _noise_record(problem, passes)
    _record_stop(summary, done.stopped, listeners.should_stop)
    if listeners.on_result:
        listeners.on_result(summary)
    write_result(out.staging, summary)      # first: small, and the numbers whatever the files after it do
    if solved.flights is not None:
        _write_single_outputs(out, scenario, summary, solved, request.robust > 0, drawing)
    else:
        write_experiment_files(out, problem, "optimize", summary, solved.flown, done.per_experiment, "optimum",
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
    from ..matching import noise

    passes: list[dict] = []
    sequential = None
    while noise.estimating(problem):
        solved = _solve(problem, fmu, starts, request, listeners, bounds=False)     # only its sigmas are kept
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


def _write_single_outputs(out: OutputFolder, scenario: Scenario, summary: dict, solved, robust: bool,
                          drawing: Drawing | None) -> None:
    """The outputs of one component reference: the target, guess, optimum (and nominal,
    motor-off) flights' trajectories, residuals and figures (report.experiment_outputs), J's
    history, the motor, the identifiability report's flights, then report.html."""
    flights, study, times = solved.flights, solved.study, solved.flights.times
    with Figures(drawing) as figures:
        figures.draw(history_figure, out.file(HISTORY_FILE), history_points(solved.fit.result.history),
                     scenario.objective.weights, run_title(scenario, out))
        flights.write(out, scenario.as_experiments(),
                      {"target": "full weight (target)", "guess": "similarity guess", "nominal": "nominal optimum",
                       "optimum": "robust optimum" if robust else "optimum", "no_thrust": "optimum, motor off"},
                      "optimum", figures)
        draw_motor(out, study, times, run_title(scenario, out), figures)
        if solved.fit.stage is not None:
            write_sensitivity(out, times, solved.fit.stage.report.sensitivity)
    write_report_page(out, scenario, "optimize", summary,
                      {"full weight": summary["reference"], "similarity guess": summary["initial_guess"],
                       "optimum": summary["parameters"]},
                      {"full weight": (0.0, 0.0), "optimum": (summary["J"], summary["epsilon"]),
                       "similarity guess": (summary["J_initial"], summary["epsilon_initial"])}, "optimum",
                      [("weighting", summary["weighting"]["description"]),
                       ("iterations", str(summary["iterations"])), ("wall time", f"{summary['wall_time_s']:.1f} s")])


def _with_static_margin(space: DesignSpace, margin: float | None, guess: SimilarityGuess | None) -> DesignSpace:
    """Add x_cm >= x_cp(bottom of the window) + margin L when the scenario asks for it (and its
    reference components' x_cp is known: guess)."""
    if margin is None or guess is None or "x_cm" not in space.free:
        return space
    floor = guess.x_cp_low + margin * guess.vehicle_length
    constraint = LinearConstraint("static_margin_min", {"x_cm": 1.0}, floor, None)
    return replace(space, constraints=space.constraints + (constraint,))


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
           profile: str | None = None, bounds: bool = True) -> _Solved:
    """One fit of `scenario` (a list of experiments; its engine made for it: its sigmas are in every
    worker's evaluator). starts: a list of (label, design), or (first, multistart, seed) for the
    named or given start and the spread starts; the first of these one experiment at a time first
    where studies.sequential applies. With one component reference (the short form, or a list of
    one) the stages of studies.fit.Stages apply and its flights are flown for the outputs. bounds:
    the Cramer-Rao bounds at the fit, or not."""
    from ..matching.experiments import case_evaluator
    from ..studies.fit import Stages, fit
    from ..studies.identification import identification_stage
    from ..studies.sequential import applies, sequential_start

    config = scenario.optimization
    sequential = None
    with ExitStack() as stack:
        evaluator = stack.enter_context(case_evaluator(scenario, fmu))
        guess = similarity_guess(scenario, evaluator)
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
        one = one_component(scenario, evaluator)
        stages = Stages(on_step=listeners.on_step, bounds=bounds)
        if one is not None:
            def identification(result, factors, engine):
                assert guess is not None
                return identification_stage(one, space, engine, guess, result.best.design, factors,
                                            fallback=config.flat_fallback, cost=result.best.cost,
                                            should_stop=listeners.should_stop)
            times = one.target.times
            stages = Stages((one.target_states, float(times[-1] - times[0])),
                            identification if guess is not None else None, listeners.on_step, bounds)
        done = fit(scenario, runner, starts, space=space, stages=stages, on_iteration=listeners.on_iteration,
                   should_stop=listeners.should_stop, robust=robust, profile_of=profile)
        flown = fit_flights(scenario, evaluator, done.design)
        if one is None or guess is None:
            return _Solved(done, flown, sequential, guess)
        pairs = {} if done.stage is None else {"optimum": done.stage.centre, "nominal": done.stage.centre}
        designs = {"guess": guess.design, **({"nominal": done.nominal_design} if done.robust else {}),
                   "optimum": done.design}
        flights, study = fly(one, designs, "optimum", pairs)
        return _Solved(done, flown, sequential, guess, flights, study)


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
    from ..matching.weighting import describe
    from ..studies.identification import report_summary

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
        **motor_summary(solved.study),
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
    from ..matching.experiments import fitted_samples
    from ..matching.noise import residual_sigmas

    return {e.name: residual_sigmas(e.reference, fitted_samples(e.reference, flown[e.name]["optimum"],
                                                                per_experiment[e.name].design))
            for e in scenario.experiments if isinstance(e.reference, FileReference)}


def _noise_record(scenario: Scenario, passes: list[dict]) -> dict:
    """result.json's noise_estimate: each estimated channel's sigma (SI and its declared unit) and
    each pass of the relaxation."""
    from ..io.telemetry import UNITS
    from ..matching.noise import TOLERANCE

    estimated = {}
    for e in scenario.experiments:
        if isinstance(e.reference, FileReference):
            estimated[e.name] = {c.output: {"sigma_si": c.sigma, "sigma": c.sigma / UNITS[c.unit][1], "unit": c.unit}
                                 for c in e.reference.channels if c.estimated}
    return {"sigmas": estimated, "passes": passes, "converged": passes[-1]["change"] <= TOLERANCE,
            "method": "output-error relaxation: sigma_c^2 = mean of the squared residuals at each pass's fit"}


def _fit_summary(scenario: Scenario, fmu, done, workers) -> dict:
    """result.json of a fit: the optimize form's scores of the experiments' flights at the fit
    (J_channels = sum_e w_e J_e,c as J = sum_e w_e J_e; epsilon and epsilon_channels the largest
    over the experiments: epsilon of the weighted channels, as each experiment's), each
    experiment's own, the Cramer-Rao bounds."""
    from ..matching.experiments import stack

    result, best, design = done.result, done.result.best, done.design
    first = done.robust.nominal.best if done.robust else best      # where the fit started
    free = scenario.optimization.free
    total = stack(design, [(e, done.per_experiment[e.name]) for e in scenario.experiments])
    return {
        "status": result.status, "message": result.message, "J": best.J, "J_start": first.J_start,
        "epsilon": total.epsilon,
        "J_channels": by_channel(total.J_channels),
        "epsilon_channels": by_channel(total.epsilon_channels),
        "parameters": {k: design[k] for k in free},
        "initial_guess": {k: first.start_design[k] for k in free},
        "reference": fit_references(scenario),
        "experiments": experiment_scores(scenario, done.per_experiment),
        "optimality": optimality_record(best, scenario),
        "active_bounds": best.active, "iterations": best.iterations, "evaluations": result.evaluations,
        "cramer_rao": cramer_rao_record(done),
        "fit_quality": fit_quality_record(scenario, done.robust.per_experiment if done.robust else done.per_experiment,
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
    """result.json's intervals (studies.intervals) and profile, when one was asked for
    (studies.intervals.profile), or {unavailable: why}."""
    return {**({} if done.intervals is None else {"intervals": done.intervals}),
            **({} if done.profile is None else {"profile": done.profile})}


def _robust_fit_summary(robust, free) -> dict:
    """result.json's robust: the robust design's settings, run, both optima and their comparison."""
    result = robust.result
    return {**robust.settings, "status": result.status, "iterations": result.best.iterations,
            "evaluations": result.evaluations, "J_nominal_fit": robust.nominal.best.J,
            "nominal_optimum": {k: robust.nominal.best.design[k] for k in free},
            "robust_optimum": {k: result.best.design[k] for k in free},
            "comparison": robust.comparison, "wall_time_s": result.wall_time_s}
