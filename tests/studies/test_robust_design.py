"""Robust design: common random numbers across iterations, and the pool gives the serial numbers."""

import numpy as np
import pytest

from orchestrator.config.scenario import load_scenario
from orchestrator.engines.pool import ProcessPoolEngine
from orchestrator.engines.serial import SerialEngine
from orchestrator.matching.cases import CaseEvaluator
from orchestrator.matching.design_space import DesignSpace
from orchestrator.matching.optimize import Settings, optimise
from orchestrator.studies.robust_design import RobustObjective
from tests.matching.synthetic import TRUE, write_synthetic

N = 4
OTHER = {**TRUE, "x_cm": -0.01, "Ixx": 0.7}


def test_robust_objective_keeps_each_samples_draws_across_iterations(tmp_path, fmu_path):
    scenario = load_scenario(write_synthetic(tmp_path, fmu_path))
    robustness = scenario.robustness
    with CaseEvaluator(scenario, fmu_path) as evaluator:
        objective = RobustObjective(SerialEngine(evaluator), scenario, robustness, N, robustness.seed)
        a, b = objective.cases(TRUE), objective.cases(OTHER)
        for case_a, case_b in zip(a, b, strict=True):
            assert case_a.start == case_b.start and case_a.shared == case_b.shared
            assert case_a.candidate == case_b.candidate
            for k in ("x_cm", "Ixx"):        # relative spreads: the same variate scales each design
                assert case_a.design[k] / TRUE[k] == pytest.approx(case_b.design[k] / OTHER[k], rel=1e-14)
        assert len({tuple(sorted(c.start.items())) for c in a}) == N      # the samples differ
        first = objective.map([OTHER])[0]
        space = DesignSpace.for_scenario(scenario)
        optimise(space, objective, [("robust", OTHER)],
                 Settings(penalty=1e3, ftol=1e-6, max_iterations=2, fd_step=1e-4))
        again = objective.map([OTHER])[0]
    assert again.J == first.J and first.ok
    assert all(set(used) == set(range(N)) and len(used) % N == 0 for used in objective.indices_used)
    assert len(objective.indices_used) >= 3          # start, gradients, line search: the same N seeds each time


def test_robust_objective_on_the_pool_equals_serial(tmp_path, fmu_path):
    scenario = load_scenario(write_synthetic(tmp_path, fmu_path))
    robustness = scenario.robustness
    designs = [TRUE, OTHER]
    with CaseEvaluator(scenario, fmu_path) as evaluator:
        serial = RobustObjective(SerialEngine(evaluator), scenario, robustness, N, 3, k=1.0).map(designs)
    pool = ProcessPoolEngine(scenario, fmu_path, 2)
    try:
        parallel = RobustObjective(pool, scenario, robustness, N, 3, k=1.0).map(designs)
    finally:
        pool.close()
    assert [e.J for e in parallel] == [e.J for e in serial]
    assert [e.J_channels for e in parallel] == [e.J_channels for e in serial]
    assert all(e.ok and np.isfinite(e.J) for e in serial)
