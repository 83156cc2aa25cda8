"""Which new flight would determine the parameters best (docs/matching.md, "Experiment design").

Each candidate flight of the scenario's flight_design: (orchestrator.config.flight_design)
repeats one experiment (`like`: its reference, channels, sigmas and sample times, or its
reference component) from its own start and environment. Its Fisher matrix F_c at the
current estimate comes from the same central differences as the bounds (studies.fit.jacobians:
2 n + 1 designs); it needs no data, as the Jacobian of (y - d) / sigma is that of y / sigma.
With F the scenario's own (the sum over its experiments), the chosen parameters' covariance
with the candidate added is C_c = ((F + F_c)^-1)_PP (matching.information), and

    A-optimal   shrink = sqrt(tr C_now / tr C_c)    (the scaled variances: each in its bound range)
    D-optimal   shrink = (det C_now / det C_c)^(1 / 2k)   (k parameters: the bounds' geometric mean)

Candidates are ranked by shrink, largest first (Goodwin & Payne, Dynamic System
Identification, 1977, Ch. 6; Jategaonkar, Flight Vehicle System Identification, 2006, Ch. 9).
A file reference's sensor error terms and robust loss are not repeated: a new flight has its
own sensors, and its samples are not yet wild.
"""

import dataclasses
import math

import numpy as np

from ..config.experiments import FileReference, Loss, MatchExperiment, SensorModel
from ..config.flight_design import CandidateFlight
from ..config.scenario import Scenario
from ..matching.design_space import DesignSpace
from ..matching.experiments import ExperimentSet
from ..matching.information import cramer_rao
from .fit import InformationUnavailable, jacobians


def candidate_experiment(like: MatchExperiment, flight: CandidateFlight) -> MatchExperiment:
    """The experiment a candidate flight would add: `like`'s reference from the flight's start."""
    reference = like.reference
    if isinstance(reference, FileReference):
        reference = dataclasses.replace(reference, sensor=SensorModel(), loss=Loss())
    return MatchExperiment(flight.name, flight.initial_state, flight.environment, reference, 1.0)


def with_candidates(scenario: Scenario) -> Scenario:
    """The scenario (as a list of experiments) with every candidate flight as one more experiment:
    what the engine's evaluator must hold."""
    design = scenario.flight_design
    assert design is not None
    scenario = scenario.as_experiments()
    like = scenario.experiment_named(design.like or scenario.experiments[0].name)
    return dataclasses.replace(scenario, experiments=scenario.experiments
                               + tuple(candidate_experiment(like, f) for f in design.flights))


def _criterion(covariance: np.ndarray, scaled: np.ndarray, chosen: list[int], kind: str) -> float:
    """tr C_PP (A) or log det C_PP (D) of the chosen parameters (inf when one is unseen)."""
    if not np.all(np.isfinite(scaled[chosen])):
        return math.inf
    block = covariance[np.ix_(chosen, chosen)]
    if kind == "A":
        return float(np.trace(block))
    sign, logdet = np.linalg.slogdet(block)
    return float(logdet) if sign > 0 else -math.inf


def _shrink(now: float, after: float, kind: str, k: int) -> float:
    if math.isinf(now) and not math.isinf(after):
        return math.inf
    if math.isinf(after):
        return 0.0
    return math.sqrt(now / after) if kind == "A" else math.exp((now - after) / (2 * k))


def rank_flights(scenario: Scenario, engine, design: dict) -> dict:
    """flight_design.json: the current bounds of the chosen parameters at `design`, and each
    candidate's bounds and shrink with it added, ranked; `engine` holds with_candidates(scenario)."""
    plan = scenario.flight_design
    assert plan is not None
    everything = with_candidates(scenario)
    current = scenario.as_experiments()
    count = len(current.experiments)
    space = DesignSpace.for_scenario(current)
    design = {**space.fixed, **{k: design.get(k, scenario.free_value(k)) for k in space.free}}
    chosen = [space.free.index(p) for p in plan.parameters]
    span = space.span[chosen]

    def scenario_of(experiments: tuple) -> Scenario:
        return dataclasses.replace(everything, experiments=experiments)

    own = jacobians(current, ExperimentSet(engine, scenario_of(current.experiments)), space, design)
    F = np.sum(list(own.fisher().values()), axis=0)
    now = cramer_rao(F)
    score_now = _criterion(now.covariance, now.scaled, chosen, plan.criterion)
    flights: list[dict] = []
    trajectories = own.flights
    for experiment, flight in zip(everything.experiments[count:], plan.flights, strict=True):
        entry: dict = {"name": flight.name, "given": dict(flight.given)}
        try:
            found = jacobians(scenario_of((experiment,)), ExperimentSet(engine, scenario_of((experiment,))),
                              space, design)
        except (InformationUnavailable, np.linalg.LinAlgError) as error:
            trajectories += 2 * len(space.free) + 1
            flights.append({**entry, "unavailable": str(error)})
            continue
        trajectories += found.flights
        after = cramer_rao(F + found.fisher()[flight.name])
        shrink = _shrink(score_now, _criterion(after.covariance, after.scaled, chosen, plan.criterion),
                         plan.criterion, len(chosen))
        bounds = after.scaled[chosen] * span
        before = now.scaled[chosen] * span
        flights.append({**entry, "shrink": shrink,
                        "bounds": dict(zip(plan.parameters, bounds.tolist(), strict=True)),
                        "shrink_by_parameter": {p: (b / a if a > 0 else math.inf)
                                                for p, b, a in zip(plan.parameters, before, bounds, strict=True)}})
    ranked = sorted((f for f in flights if "shrink" in f), key=lambda f: -f["shrink"])
    for rank, ranked_flight in enumerate(ranked, start=1):
        ranked_flight["rank"] = rank
    return {"parameters": list(plan.parameters), "criterion": plan.criterion,
            "like": plan.like or current.experiments[0].name, "design": design,
            "current": {"experiments": [e.name for e in current.experiments],
                        "bounds": dict(zip(plan.parameters, (now.scaled[chosen] * span).tolist(), strict=True))},
            "flights": ranked + [f for f in flights if "shrink" not in f], "trajectories": trajectories}
