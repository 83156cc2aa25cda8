"""A CaseEvaluator keeps the targets it flew under other conditions: a case whose conditions
come back is scored against the kept flight, with the numbers a fresh evaluator gives."""

import numpy as np

from orchestrator.config.scenario import load_scenario
from orchestrator.matching import cases
from orchestrator.matching.cases import Case, CaseEvaluator
from orchestrator.studies.sampling import sample, variates
from tests.conftest import EXAMPLE


def _scores(result) -> tuple:
    e = result.evaluation
    return (result.status, e.J, e.J_channels, e.epsilon, e.epsilon_channels, e.residual.tobytes())


def test_kept_targets_score_as_fresh_flights_bit_for_bit(native_fmu_path, monkeypatch):
    scenario = load_scenario(EXAMPLE)
    robustness = scenario.robustness_section()
    design = scenario.design(scenario.objective.candidate)
    dispersed = [sample(robustness, scenario, design, i, 4).case for i in range(3)]
    assert all(c.conditions() for c in dispersed) and len({c.conditions() for c in dispersed}) == 3
    moved = {**design, "m": design["m"] * 0.9}
    order = [dispersed[0], Case(design=moved, start=dispersed[0].start, shared=dispersed[0].shared),
             dispersed[1], Case(design=design), dispersed[0], dispersed[2], dispersed[1], dispersed[2]]
    fresh = []
    for case in order:
        with CaseEvaluator(scenario, native_fmu_path) as alone:
            fresh.append(_scores(alone.evaluate_case(case)))
    monkeypatch.setattr(cases, "TARGETS_KEPT", 2)           # a third conditions evict the least recently used
    with CaseEvaluator(scenario, native_fmu_path) as evaluator:
        got = [_scores(evaluator.evaluate_case(case)) for case in order]
        flown = evaluator.targets_flown
    assert got == fresh
    assert flown == 4     # 0 (kept for the moved design and when it comes back), 1, 2 (evicts 1), 1 again


def test_a_sample_from_kept_variates_is_the_sample_drawn_again():
    scenario = load_scenario(EXAMPLE)
    robustness = scenario.robustness_section()
    design = scenario.design(scenario.objective.candidate)
    for i in (0, 7):
        kept = variates(robustness, i, 3)
        assert np.array_equal(kept, variates(robustness, i, 3))
        assert sample(robustness, scenario, design, i, 3, kept) == sample(robustness, scenario, design, i, 3)


def test_a_serial_engine_leaves_its_shared_evaluator_scoring_the_nominal_target(native_fmu_path):
    """The serial engine shares the job's evaluator: after a stream of dispersed cases (a robust
    design, its comparison) the job's own evaluate() must score against the scenario's own
    target again, as with any other engine (before: against the last case's target)."""
    from orchestrator.engines.serial import SerialEngine

    scenario = load_scenario(EXAMPLE)
    robustness = scenario.robustness_section()
    design = scenario.design(scenario.objective.candidate)
    dispersed = [(i, sample(robustness, scenario, design, i, 2).case) for i in range(2)]
    with CaseEvaluator(scenario, native_fmu_path) as fresh:
        expected = fresh.evaluate(design)
        steps = fresh.n_steps
    with CaseEvaluator(scenario, native_fmu_path) as shared:
        results = list(SerialEngine(shared).stream(dispersed))
        assert all(r.status == "ok" for _k, r in results)
        after = shared.evaluate(design)
        assert shared.n_steps == steps
    assert (after.J, after.J_channels, after.epsilon) == (expected.J, expected.J_channels, expected.epsilon)
