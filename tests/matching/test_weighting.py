"""Channel weighting: `none` is the method's J exactly; output error is invariant to a channel's units."""

import dataclasses

import numpy as np
import pytest

from orchestrator.config.scenario import load_scenario
from orchestrator.engines.serial import SerialEngine
from orchestrator.fmi.master import Trajectory
from orchestrator.matching.cases import CaseEvaluator
from orchestrator.matching.design_space import DesignSpace
from orchestrator.matching.optimize import Settings, optimise
from orchestrator.matching.weighting import normalise_factors, weighted_cost
from orchestrator.studies.weighted_run import run_weighted

from .synthetic import TRUE, write_synthetic

START = {**TRUE, "x_cm": 0.0, "Ixx": 0.7}
V = 6   # index of v in STATE_NAMES


class Rescaled(CaseEvaluator):
    """The same flights with channel `index` of target and candidate expressed in other units (x factor)."""

    def __init__(self, scenario, fmu, index: int, factor: float):
        self.index, self.factor = index, factor
        super().__init__(scenario, fmu)
        self.target_states = self.target_states.copy()
        self.target_states[:, index] *= factor

    def fly(self, design, overrides=None):
        trajectory, ok, message = super().fly(design, overrides)
        values = trajectory.values.copy()
        values[:, trajectory.names.index("v")] *= self.factor
        return Trajectory(trajectory.names, trajectory.times, values), ok, message


def _scenario(tmp_path, fmu_path, extra=""):
    # a biased target: the candidate cannot match it exactly (its mass differs), so R > 0
    path = write_synthetic(tmp_path, fmu_path, extra_objective=extra,
                           weights="u: 1, v: 1, w: 1, p_bar: 1, q: 1, r: 1")
    scenario = load_scenario(path)
    target = dataclasses.replace(scenario.components["target"],
                                 parameters={**scenario.components["target"].parameters, "m": 9.0})
    return dataclasses.replace(scenario, components={**scenario.components, "target": target})


def test_weighting_none_reproduces_the_methods_J_exactly(tmp_path, fmu_path):
    scenario = _scenario(tmp_path, fmu_path)
    assert scenario.objective.weighting.is_raw
    with CaseEvaluator(scenario, fmu_path) as evaluator:
        space = DesignSpace.for_scenario(scenario)
        factors = normalise_factors("none", scenario.objective.weights, evaluator.target_states)
        assert factors is None
        evaluation = evaluator.evaluate(START)
        assert weighted_cost(evaluation, factors) == evaluation.J
        plain = optimise(space, SerialEngine(evaluator), [("s", START)], Settings.of(scenario.optimization))
        times = evaluator.target.times
        weighted = run_weighted(scenario, evaluator.target_states, times[-1] - times[0],
                                SerialEngine(evaluator), space, [("s", START)])
    assert weighted.result.best.design == plain.best.design
    assert weighted.result.best.J == plain.best.J == weighted.result.best.cost
    assert [h.J for h in weighted.result.history] == [h.J for h in plain.history]


def _output_error_optimum(scenario, fmu_path, factor):
    with Rescaled(scenario, fmu_path, V, factor) as evaluator:
        space = DesignSpace.for_scenario(scenario)
        times = evaluator.target.times
        run = run_weighted(scenario, evaluator.target_states, times[-1] - times[0],
                           SerialEngine(evaluator), space, [("s", START)])
        return space.to_scaled(run.result.best.design), run


@pytest.mark.parametrize("cost", ["output_error", "weighted"])
def test_output_error_is_invariant_to_a_channels_units(tmp_path, fmu_path, cost):
    """v in m/s or in mm/s: the same output-error optimum; the raw W moves (the control)."""
    extra = "\n  cost: output_error\n  output_error: {tolerance: 1.0e-3}" if cost == "output_error" else ""
    scenario = _scenario(tmp_path, fmu_path, extra)
    base, run = _output_error_optimum(scenario, fmu_path, 1.0)
    scaled, run_scaled = _output_error_optimum(scenario, fmu_path, 1000.0)
    if cost == "output_error":
        assert run.converged and run_scaled.converged and len(run.passes) == len(run_scaled.passes) >= 2
        np.testing.assert_allclose(scaled, base, rtol=0, atol=1e-9)
    else:
        assert np.max(np.abs(scaled - base)) > 1e-3
