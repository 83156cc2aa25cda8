"""What `trajmatch optimize` computes after the similarity guess, in order.

1. SLSQP under the scenario's weighting (orchestrator.studies.weighted_run);
2. the identifiability report at its optimum (2 n more flights: the optimum's own
   trajectory is the centre) and, with optimization.flat_fallback, the flat
   parameters at their similarity values and the rest optimised again
   (orchestrator.studies.identification);
3. with --robust N: SLSQP on the mean (+ k std) of the cost over N dispersed
   cases from that nominal optimum, in the same space, and both designs
   compared on fresh samples (orchestrator.studies.robust_design).
"""

import math
from dataclasses import dataclass

from ..config.parameters import FREE_PARAMETERS
from ..config.scenario import Scenario
from ..matching.design_space import DesignSpace
from ..matching.optimize import OptimizationResult
from ..matching.similarity import SimilarityGuess
from ..matching.status import RunStatus
from ..matching.weighting import describe
from .identification import Stage, identification_stage, report_summary
from .robust_design import RobustObjective, compare_designs
from .weighted_run import WeightedRun, run_weighted


@dataclass(frozen=True)
class Plan:
    result: OptimizationResult          # the run whose optimum is `design` (robust, else nominal)
    nominal: WeightedRun
    stage: Stage | None                 # None: the run was stopped before the report
    nominal_design: dict                # after the fallback
    design: dict                        # the result: the robust optimum with --robust, else nominal_design
    robust: WeightedRun | None
    comparison: dict | None
    flown: dict                         # output name -> (Evaluation, Trajectory) already flown
    robust_settings: dict
    stopped: str | None = None          # the step a stop request ended ("the robust optimisation"), if any


def design_plan(scenario: Scenario, evaluator, engine, space: DesignSpace, starts: list,
                guess: SimilarityGuess, *, on_iteration=None, robust: int = 0, robust_k: float = 0.0,
                robust_check: int | None = None, should_stop=None, on_step=None) -> Plan:
    """Steps 1-3 above. A stop request (should_stop() true) ends the plan after the
    current step, keeping its best point, and names that step (Plan.stopped); an
    optimisation in which no candidate could be scored ends it too (there is nothing
    to analyse). on_step(text): told as each step after the nominal optimisation starts."""
    stop = should_stop or (lambda: False)
    tell = on_step or (lambda _text: None)
    times = evaluator.target.times
    duration = float(times[-1] - times[0])
    nominal = run_weighted(scenario, evaluator.target_states, duration, engine, space, starts,
                           on_iteration=on_iteration, should_stop=should_stop)
    best = nominal.result.best
    if nominal.result.status == "interrupted" or not math.isfinite(best.J):
        return Plan(nominal.result, nominal, None, best.design, best.design, None, None, {}, {},
                    "the optimisation" if nominal.result.status == "interrupted" else None)
    tell(f"identifiability at the optimum ({2 * len(space.free)} more flights)")
    stage = identification_stage(evaluator, space, engine, guess, best.design, nominal.factors,
                                 fallback=scenario.optimization.flat_fallback, cost=best.cost,
                                 should_stop=should_stop)
    design = stage.fallback.design
    flown = {"optimum": stage.centre, "nominal": stage.centre} if design == best.design else {}
    stopped = "the identifiability report and flat fallback" if stop() else None
    if not robust or stopped:
        return Plan(nominal.result, nominal, stage, design, design, None, None, flown, {}, stopped)
    robustness = scenario.robustness
    assert robustness is not None       # config.robustness.check_robust
    objective = RobustObjective(engine, scenario, robustness, robust, robustness.seed, robust_k)
    robust_space = stage.fallback.space or space
    tell(f"robust optimisation over {robust} dispersed cases per design")
    robust_run = run_weighted(scenario, evaluator.target_states, duration, objective, robust_space,
                              [("robust", design)], on_iteration=on_iteration, should_stop=should_stop)
    check = robust_check or robustness.samples
    comparison = None
    if robust_run.result.status == "interrupted":
        stopped = "the robust optimisation"
    else:
        tell(f"comparing the nominal and robust optima on {check} fresh cases each")
        comparison = compare_designs(engine, scenario, robustness,
                                     {"nominal": design, "robust": robust_run.result.best.design},
                                     check, robustness.seed + 1, nominal.factors, should_stop=stop)
        stopped = "the comparison of the nominal and robust optima" if comparison is None else None
    settings = {"samples": robust, "k": robust_k, "seed": robustness.seed,
                "trajectories": objective.trajectories, "check_samples": check,
                "check_seed": robustness.seed + 1}
    return Plan(robust_run.result, nominal, stage, design, robust_run.result.best.design, robust_run,
                comparison, {"nominal": stage.centre} if design == best.design else {}, settings, stopped)


def _passes(run: WeightedRun) -> dict:
    return {"passes": len(run.passes), "converged": run.converged,
            "R": [list(p.R) for p in run.passes], "R_change": [p.change for p in run.passes],
            "J": [p.result.best.J for p in run.passes], "cost": [p.result.best.cost for p in run.passes]}


def plan_summary(plan: Plan, scenario: Scenario, guess: SimilarityGuess) -> dict:
    """result.json's additions (and replacements): weighting, identifiability, fallback, robust
    design; status "interrupted" when a stop request ended any step (the exit code says so too)."""
    summary = _plan_summary(plan, scenario, guess)
    if plan.stopped:
        summary.update(interrupted(plan.stopped))
        if "robust" in summary:
            summary["robust"]["status"] = "interrupted"
    return summary


def interrupted(step: str, note: str = "the best point so far is the result") -> dict:
    """result.json's status, message and stopped_during for a run a stop signal ended in `step`."""
    return {"status": RunStatus.INTERRUPTED, "stopped_during": step,
            "message": f"interrupted (stop signal) during {step}; {note}"}


def _plan_summary(plan: Plan, scenario: Scenario, guess: SimilarityGuess) -> dict:
    scenario_weighting = plan.nominal
    weighting = scenario.objective.weighting
    if plan.stage is None:
        return {"weighting": {"normalise": weighting.normalise, "cost": weighting.cost,
                              "description": describe(weighting)},
                "identifiability": {"skipped": "no report: " + ("the run was stopped first"
                                                               if plan.result.status == "interrupted"
                                                               else "no candidate could be scored")}}
    fallback = plan.stage.fallback
    if plan.robust is not None:
        active = plan.result.best.active
    elif fallback.result is not None:
        active = fallback.result.best.active
    else:
        active = plan.nominal.result.best.active
    active = list(active) + [f"{p} = similarity value (flat)" for p in fallback.parameters]
    summary: dict = {
        "parameters": {k: plan.design[k] for k in (*FREE_PARAMETERS, *scenario.optimization.free)
                       if k in plan.design},
        "active_bounds": active,
        "optimizer_optimum": plan.nominal.result.best.design,
        "weighting": {"normalise": weighting.normalise, "cost": weighting.cost,
                      "description": describe(weighting)},
        "flat_fallback": scenario.optimization.flat_fallback,
        "cost": plan.result.best.cost,
        "channel_factors": None if plan.nominal.factors is None else list(plan.nominal.factors),
        "identifiability": report_summary(plan.stage.report, fallback, guess),
        "evaluations_total": (plan.nominal.evaluations + plan.stage.report.sensitivity.flown
                              + (plan.stage.fallback.result.evaluations if plan.stage.fallback.result else 0)
                              + (plan.robust_settings["trajectories"] if plan.robust else 0)
                              + (plan.comparison["trajectories"] if plan.comparison else 0)),
    }
    if scenario_weighting.passes:
        summary["output_error"] = _passes(scenario_weighting)
    if plan.robust is not None:
        summary["robust"] = {**plan.robust_settings, "status": plan.result.status,
                             "iterations": plan.result.best.iterations,
                             "evaluations": plan.robust.evaluations,
                             "nominal_optimum": plan.nominal_design, "robust_optimum": plan.design,
                             "comparison": plan.comparison,
                             "wall_time_s": plan.result.wall_time_s}
    return summary

