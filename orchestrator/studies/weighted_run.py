"""The optimisation under the scenario's channel weighting, nominal or robust.

normalise: the factors are fixed from the recorded target before the run.
cost: output_error: passes of SLSQP with R fixed, R re-estimated at each pass's
optimum (orchestrator.matching.weighting.output_error_passes); every pass after
the first starts from the previous optimum. With a RobustObjective as the
engine, the factors go to it (it weights each sample's cost) and the solver
minimises its aggregate as is.
"""

from dataclasses import dataclass

import numpy as np

from ..config.scenario import Scenario
from ..matching.design_space import DesignSpace
from ..matching.optimize import OptimizationResult, Settings, never_stop, optimise
from ..matching.weighting import Pass, normalise_factors, output_error_passes
from .robust_design import RobustObjective


@dataclass(frozen=True)
class WeightedRun:
    result: OptimizationResult          # the last pass
    factors: np.ndarray | None          # the channel factors of the last pass (None: the method's J)
    passes: tuple[Pass, ...]            # output error only
    converged: bool | None              # output error: R changed by < tolerance at the last pass
    evaluations: int                    # over every pass


def run_weighted(scenario: Scenario, target_states: np.ndarray, duration: float, engine, space: DesignSpace,
                 starts: list, *, on_iteration=None, should_stop=None) -> WeightedRun:
    """SLSQP from `starts` under objective.normalise / objective.cost; should_stop() as in
    matching.optimize.optimise."""
    objective, config = scenario.objective, scenario.optimization
    weighting = objective.weighting
    robust = engine if isinstance(engine, RobustObjective) else None

    def run(factors, run_starts) -> OptimizationResult:
        if robust is not None:
            robust.factors = factors
        return optimise(space, engine, run_starts, Settings.of(config), on_iteration=on_iteration,
                        factors=None if robust is not None else factors,
                        should_stop=should_stop or never_stop)

    if weighting.cost != "output_error":
        factors = normalise_factors(weighting.normalise, objective.weights, target_states)
        result = run(factors, starts)
        return WeightedRun(result, factors, (), None, result.evaluations)

    start_channels = engine.map([starts[0][1]])[0].J_channels
    state: dict = {"starts": starts, "factors": None, "evaluations": 1}

    def one_pass(factors, k):
        result = run(factors, state["starts"] if k == 0 else [(f"pass {k + 1}", state["best"])])
        state.update(best=result.best.design, factors=factors,
                     evaluations=state["evaluations"] + result.evaluations)
        return result, result.best.J_channels

    passes, converged = output_error_passes(one_pass, start_channels, objective.weights, duration,
                                            target_states, weighting.tolerance, weighting.max_passes)
    return WeightedRun(passes[-1].result, state["factors"], tuple(passes), converged, state["evaluations"])
