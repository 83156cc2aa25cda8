"""The identifiability report of a design, and the flat-parameter fallback.

identify(): the 2 n central-difference flights around a design (the centre's own
trajectory reused when given: orchestrator.matching.sensitivity), then
Fisher information, Cramer-Rao bounds and flat directions
(orchestrator.matching.identifiability). fall_back(): every parameter a flat
finding is attributed to takes its similarity rule's value (clipped to the
feasible set), and the other free parameters are optimised again from the
optimum (docs/method.md, "Identifiability").
"""

from dataclasses import dataclass, replace

import numpy as np

from ..config.scenario import Scenario
from ..errors import RunError
from ..matching.design_space import DesignSpace
from ..matching.evaluation import Evaluation, Evaluator
from ..matching.identifiability import Identifiability, analyse
from ..matching.optimize import OptimizationResult, Settings, never_stop, optimise
from ..matching.sensitivity import CENTRAL_STEP, Sensitivity, sensitivity_at
from ..matching.similarity import SimilarityGuess
from ..matching.weighting import weighted_cost


@dataclass(frozen=True)
class Report:
    """identify()'s answer: the flights' sensitivities, the identifiability found in them, and the
    design (SI) they were flown around."""

    sensitivity: Sensitivity
    identifiability: Identifiability
    design: dict


@dataclass(frozen=True)
class Fallback:
    enabled: bool
    parameters: dict            # name -> {"optimum": value, "value": value, "rule": reason}
    result: OptimizationResult | None
    design: dict                # the design after the fallback (the optimum when none applied)
    cost_before: float
    cost_after: float
    space: DesignSpace | None = None    # the space with the flat parameters fixed (None: unchanged)

    @property
    def applied(self) -> bool:
        return bool(self.parameters)


def identify(evaluator: Evaluator, space: DesignSpace, design: dict, factors=None, *,
             centre: tuple[Evaluation, np.ndarray] | None = None, step: float = CENTRAL_STEP) -> Report:
    """Sensitivities and identifiability at `design` (SI); factors: the cost's channel factors."""
    scenario: Scenario = evaluator.scenario
    sensitivity = sensitivity_at(evaluator, space, space.to_scaled(design), step=step, centre=centre)
    analysis = analyse(sensitivity, scenario.objective.weights, factors, scenario.objective.weighting.noise,
                       space.span, weighted_cost(sensitivity.centre, factors), design)
    return Report(sensitivity, analysis, dict(design))


def rule_values(guess: SimilarityGuess) -> dict:
    """parameter -> (value, reason) of the similarity rules that set a free parameter."""
    return {r.parameter: (r.value, r.reason) for r in guess.rules if not r.reason.startswith("fixed")}


def fall_back(report: Report, space: DesignSpace, engine, guess: SimilarityGuess, scenario: Scenario, *,
              enabled: bool, factors=None, cost_before: float = float("nan"), should_stop=None) -> Fallback:
    """Flat parameters to their similarity values; the others re-optimised (when enabled)."""
    optimum = report.design
    rules = rule_values(guess)
    flat = [p for p in report.identifiability.flat_parameters if p in rules]
    if not enabled or not flat:
        return Fallback(enabled, {}, None, dict(optimum), cost_before, cost_before)
    design = dict(optimum)
    moved = {}
    for name in flat:
        value = space.clip(name, rules[name][0], design)
        moved[name] = {"optimum": optimum[name], "value": value, "rule": rules[name][1]}
        design[name] = value
    rest = tuple(p for p in space.free if p not in flat)
    reduced = replace(space, free=rest,
                      lower=np.array([space.lower[space.free.index(p)] for p in rest]),
                      upper_bounds=np.array([space.upper_bounds[space.free.index(p)] for p in rest]),
                      fixed={**space.fixed, **{p: design[p] for p in flat}})
    config = scenario.optimization
    if not rest:
        evaluation = engine.map([design])[0]
        return Fallback(True, moved, None, design, cost_before, weighted_cost(evaluation, factors), reduced)
    result = optimise(reduced, engine, [("flat fallback", design)], Settings.of(config), factors=factors,
                      should_stop=should_stop or never_stop)
    return Fallback(True, moved, result, dict(result.best.design), cost_before, result.best.cost, reduced)


def report_summary(report: Report, fallback: Fallback | None, guess: SimilarityGuess | None) -> dict:
    """The report as plain data for result.json / identifiability.json."""
    a, s = report.identifiability, report.sensitivity
    rules = rule_values(guess) if guess else {}
    flat = []
    for f in a.flat:
        entry: dict = {"kind": f.kind, "parameter": f.parameter, "vector": list(f.vector),
                 "relative_change": f.relative_change, "words": f.words}
        if f.parameter in rules:
            entry["similarity_rule"] = {"value": rules[f.parameter][0], "reason": rules[f.parameter][1]}
        flat.append(entry)
    summary = {
        "design": report.design, "free": list(a.free), "channels": list(a.channels),
        "step_scaled": s.step, "trajectories_flown": s.flown, "samples_per_channel": a.samples,
        "noise": {c: {"sigma": sigma, "source": src} for c, sigma, src in zip(a.channels, a.noise,
                                                                             a.noise_source, strict=True)},
        "sensitivity_rms": {c: dict(zip(a.free, row.tolist(), strict=True))
                            for c, row in zip(a.channels, a.sensitivity_rms, strict=True)},
        "curvature_share": {c: dict(zip(a.free, row.tolist(), strict=True))
                            for c, row in zip(a.channels, a.curvature_share, strict=True)},
        "fisher": a.fisher, "eigenvalues": a.eigenvalues, "eigenvectors": a.eigenvectors.T,
        "condition_number": a.condition, "correlation": a.correlation,
        "crlb_scaled": dict(zip(a.free, a.crlb_scaled.tolist(), strict=True)),
        "crlb": dict(zip(a.free, a.crlb.tolist(), strict=True)),
        "cost": a.cost, "gradient_scaled": a.gradient, "curvature_scaled": a.curvature,
        "relative_change_over_range": dict(zip(a.free, a.relative_change.tolist(), strict=True)),
        "flat": flat,
    }
    if fallback is not None:
        summary["flat_fallback"] = {
            "enabled": fallback.enabled, "applied": fallback.applied, "parameters": fallback.parameters,
            "design": fallback.design, "cost_before": fallback.cost_before, "cost_after": fallback.cost_after,
            "evaluations": fallback.result.evaluations if fallback.result else 0}
    return summary


@dataclass(frozen=True)
class Stage:
    """What optimize adds after SLSQP: the report at the optimum and the fallback."""

    report: Report
    fallback: Fallback
    centre: tuple       # (Evaluation, Trajectory) of the optimum, flown once


def identification_stage(evaluator: Evaluator, space: DesignSpace, engine, guess: SimilarityGuess,
                         design: dict, factors, *, fallback: bool, cost: float, should_stop=None) -> Stage:
    """Fly the optimum once (its trajectory is the centre and goes to the outputs), its 2 n
    neighbours, analyse, then the fallback when enabled."""
    evaluation, trajectory = evaluator.evaluate_flown(design)
    if trajectory is None or not evaluation.ok:
        raise RunError(f"the optimum failed when flown again: {evaluation.message}")
    report = identify(evaluator, space, design, factors, centre=(evaluation, trajectory.values))
    resolved = fall_back(report, space, engine, guess, evaluator.scenario, enabled=fallback,
                         factors=factors, cost_before=cost, should_stop=should_stop)
    return Stage(report, resolved, (evaluation, trajectory))


def design_factors(scenario: Scenario, evaluator: Evaluator, design: dict):
    """The cost's channel factors for a report at `design` (output error: R from its own residual)."""
    from ..matching.weighting import normalise_factors, output_error_factors, residual_mean_squares

    weighting, weights = scenario.objective.weighting, scenario.objective.weights
    if weighting.cost != "output_error":
        return normalise_factors(weighting.normalise, weights, evaluator.target_states)
    evaluation = evaluator.evaluate(design)
    duration = float(evaluator.target.times[-1] - evaluator.target.times[0])
    R = residual_mean_squares(evaluation.J_channels, weights, duration, evaluator.target_states)
    return output_error_factors(R, weights)
