"""The solvers on the residual: known designs recovered, the example's optimum, the convergence test.

Targets A, B and C are the example's target vehicle flown with known mass
properties inside the candidate's bounds (issue 18), so the truth has J = 0 and
every parameter is determined (the identifiability report at A gives m to
0.15 kg). From the similarity start each solver must put every parameter
within 1e-5 of its bound range of the truth, in at most 150 trajectories, and
call it converged only with the optimality measure under its tolerance.
"""

import dataclasses

import numpy as np
import pytest

from orchestrator.engines.serial import SerialEngine
from orchestrator.matching.bound_map import bound_map
from orchestrator.matching.cases import CaseEvaluator
from orchestrator.matching.design_space import DesignSpace
from orchestrator.matching.optimality import RELATIVE_GAIN, optimality
from orchestrator.matching.optimize import Settings, _Objective, optimise
from orchestrator.matching.residual import residual_vector, with_factors
from orchestrator.matching.similarity import guess_for
from orchestrator.matching.weighting import weighted_cost

KNOWN = {"A": {"m": 10.0, "x_cm": -0.05, "Ixx": 0.62, "I": 5.2},
         "B": {"m": 14.0, "x_cm": -0.10, "Ixx": 0.58, "I": 6.0},
         "C": {"m": 12.0, "x_cm": 0.00, "Ixx": 0.70, "I": 4.8}}
EXAMPLE_J_GOAL = 5.213e5
"""The least-squares optimum of the example is J = 5.2120e5 (issue 18); the old SLSQP stopped at 5.2264e5."""


def with_target(scenario, design: dict):
    target = scenario.components["target"]
    components = {**scenario.components,
                  "target": dataclasses.replace(target, parameters={**target.parameters, **design})}
    return dataclasses.replace(scenario, components=components)


@pytest.fixture(scope="module", params=sorted(KNOWN))
def known(request, scenario, native_fmu_path):
    case = with_target(scenario, KNOWN[request.param])
    with CaseEvaluator(case, native_fmu_path) as evaluator:
        space = DesignSpace.for_scenario(case)
        yield request.param, case, evaluator, space, guess_for(case, evaluator, space)


@pytest.mark.parametrize("method", ["SLSQP", "least_squares"])
def test_known_designs_are_recovered_from_the_similarity_start(known, method):
    name, case, evaluator, space, guess = known
    options = dataclasses.replace(Settings.of(case.optimization), method=method, max_iterations=100)
    result = optimise(space, SerialEngine(evaluator), [("similarity", guess.design)], options)
    best = result.best
    error = np.abs(space.to_scaled(best.design) - space.to_scaled(KNOWN[name]))
    assert result.status == "converged", (name, best.message)
    assert best.optimality <= case.optimization.optimality_tolerance
    assert error.max() <= 1e-5, (name, dict(zip(space.free, error, strict=True)))
    assert result.evaluations <= 150
    assert best.J < 1e-6 * best.J_start


@pytest.fixture(scope="module")
def example(scenario, native_fmu_path):
    with CaseEvaluator(scenario, native_fmu_path) as evaluator:
        space = DesignSpace.for_scenario(scenario)
        yield scenario, evaluator, space, guess_for(scenario, evaluator, space)


@pytest.mark.parametrize("method", ["SLSQP", "least_squares"])
def test_the_example_reaches_its_least_squares_optimum(example, method):
    scenario, evaluator, space, guess = example
    options = dataclasses.replace(Settings.of(scenario.optimization), method=method)
    result = optimise(space, SerialEngine(evaluator), [("similarity", guess.design)], options)
    assert result.best.J <= EXAMPLE_J_GOAL
    assert result.evaluations <= 100
    assert result.status == "converged"           # the gain left is negligible on J's own scale
    best = result.best
    assert np.isfinite(best.optimality) and best.gain_scale == "cost" and best.gain_tolerance == RELATIVE_GAIN
    assert 0 <= best.predicted_gain <= RELATIVE_GAIN * best.cost
    assert "optimality" in best.message and "gain left" in best.message


def test_a_run_cut_short_is_stopped_not_converged(example):
    scenario, evaluator, space, guess = example
    options = dataclasses.replace(Settings.of(scenario.optimization), max_iterations=2)
    result = optimise(space, SerialEngine(evaluator), [("similarity", guess.design)], options)
    assert result.status == "stopped"
    assert result.best.optimality > scenario.optimization.optimality_tolerance
    assert "iteration limit" in result.best.message


def test_the_residual_is_the_cost(example):
    """r . r = J (the trapezoid rule) and, with channel factors, sum_c f_c J_c."""
    scenario, evaluator, space, guess = example
    evaluation = evaluator.evaluate(guess.design)
    r = evaluation.residual
    assert r is not None and r @ r == pytest.approx(evaluation.J, rel=1e-12)
    factors = np.linspace(0.5, 2.0, 11)
    weighted = with_factors(r, evaluation.residual_channels, factors)
    assert weighted @ weighted == pytest.approx(weighted_cost(evaluation, factors), rel=1e-12)
    flown = evaluator.fly(guess.design)[0].values
    again = residual_vector(evaluator.target.times, evaluator.target_states, flown, scenario.objective.weights)
    np.testing.assert_array_equal(again, r)


def test_forward_and_central_jacobians_agree(example):
    """Forward differences are O(h), central O(h^2): at h = 1e-4 they agree to ~1e-3 of a column."""
    scenario, evaluator, space, guess = example
    z = np.clip(space.to_scaled(guess.design) - 0.01, 0, 1)
    forward = _Objective(space, SerialEngine(evaluator), 1e3, 1e-4).raw_jacobian(z)
    central = _Objective(space, SerialEngine(evaluator), 1e3, 1e-4, jacobian="central").raw_jacobian(z)
    assert forward is not None and central is not None
    for i in range(len(z)):
        column = np.linalg.norm(central[1][:, i])
        assert np.linalg.norm(forward[1][:, i] - central[1][:, i]) < 2e-3 * column


def test_the_example_constraints_become_a_bound_on_I_minus_k_m(scenario):
    space = DesignSpace.for_scenario(scenario)
    mapping = bound_map(space)
    assert mapping.names[space.free.index("I")] == "s(-0.015625 m +1 I)"
    rng = np.random.default_rng(1)
    for w in rng.random((200, len(space.free))):
        z = mapping.to_z(w)
        assert space.feasible(z, 1e-12)                         # every box point is feasible
        np.testing.assert_allclose(mapping.to_w(z), w, atol=1e-12)
    corner = space.to_design(mapping.to_z(np.ones(len(space.free))))
    assert corner["I"] - 0.015625 * corner["m"] == pytest.approx(6.0, abs=1e-12)


def test_a_constraint_that_is_no_bound_is_refused(scenario):
    space = DesignSpace.for_scenario(scenario)
    tangled = dataclasses.replace(space, constraints=space.constraints + (
        dataclasses.replace(space.constraints[0], name="mixed", coefficients={"I": 1.0, "m": 0.5}),))
    with pytest.raises(ValueError, match="cannot be written as a bound"):
        bound_map(tangled)


def test_the_optimality_measure_on_a_known_quadratic():
    """cost = |z - c|^2 with c outside the box: at the projection omega = 0; elsewhere the
    remaining Gauss-Newton step."""
    free, H = ("a", "b"), 2 * np.eye(2)
    c = np.array([-0.5, 0.3])

    def gradient(z):
        return 2 * (z - c)

    at_optimum = optimality(gradient(np.array([0.0, 0.3])), H, np.array([0.0, 0.3]), free, [])
    assert at_optimum.measure == 0.0 and at_optimum.active == ("a = lower bound",)
    inside = optimality(gradient(np.array([0.2, 0.5])), H, np.array([0.2, 0.5]), free, [])
    assert inside.measure == pytest.approx(0.7)                 # the step to c in a: 0.2 - (-0.5)
    on_face = optimality(gradient(np.array([0.0, 0.5])), H, np.array([0.0, 0.5]), free, [])
    assert on_face.measure == pytest.approx(0.2)                # a binds; b still moves 0.5 -> 0.3
    assert on_face.multipliers[0] == pytest.approx(1.0)
