"""Identifiability on a synthetic case with a known answer: recovery, Cramer-Rao bounds
against a Monte Carlo of refits, and a parameter made irrelevant on purpose."""

import dataclasses

import numpy as np
import pytest

from orchestrator.config.scenario import load_scenario
from orchestrator.engines.serial import SerialEngine
from orchestrator.matching.cases import CaseEvaluator
from orchestrator.matching.design_space import DesignSpace
from orchestrator.matching.optimize import Settings, optimise
from orchestrator.matching.similarity import guess_for
from orchestrator.studies.identification import fall_back, identify

from .synthetic import NOISE, TRUE, write_synthetic

FIT = Settings(penalty=1e3, ftol=1e-16, max_iterations=60, fd_step=1e-7)
"""Recovery: forward differences of 1e-7 (their bias, ~h/2 = 5e-8 in z, is below the 1e-6 asked)."""
REFIT = Settings(penalty=1e3, ftol=1e-9, max_iterations=60, fd_step=1e-6)
"""Noisy refits: J ~ 3.5 at the truth drops by ~n dt = 0.08 at the fit; ftol 1e-9 of it, and the
gradient bias h/2 = 5e-7, are far below the bounds (7e-6 and 1e-4 in z)."""
REFITS = 100


@pytest.fixture(scope="module")
def synthetic(tmp_path_factory, fmu_path):
    scenario = load_scenario(write_synthetic(tmp_path_factory.mktemp("synthetic"), fmu_path))
    with CaseEvaluator(scenario, fmu_path) as evaluator:
        yield scenario, evaluator, DesignSpace.for_scenario(scenario)


def test_a_target_flown_with_a_known_design_is_recovered(synthetic):
    scenario, evaluator, space = synthetic
    truth = space.to_scaled(TRUE)
    start = space.to_design(truth + np.array([0.02, -0.02]))
    result = optimise(space, SerialEngine(evaluator), [("near", start)], FIT)
    assert result.status == "converged"
    np.testing.assert_allclose(space.to_scaled(result.best.design), truth, rtol=0, atol=1e-6)


def test_cramer_rao_bounds_match_a_monte_carlo_of_refits(synthetic):
    """REFITS = 100 SLSQP refits to the target plus seeded Gaussian noise of objective.noise.

    The sample standard deviation of M = 100 refits has a relative standard error
    1/sqrt(2 (M - 1)) = 0.071, so the 20 % tolerance is 2.8 standard errors (a correct
    bound fails it with probability ~0.5 % per parameter); the noise is seeded, so the
    check is deterministic. The mean must be within 3 standard errors of the truth.
    """
    scenario, evaluator, space = synthetic
    truth = space.to_scaled(TRUE)
    report = identify(evaluator, space, TRUE)
    assert report.sensitivity.flown == 2 * len(space.free) + 1
    assert report.identifiability.noise_source == ("stated",) * 4
    crlb = report.identifiability.crlb_scaled
    clean = evaluator.target_states.copy()
    sigma = np.zeros(clean.shape[1])
    for name, value in NOISE.items():
        sigma[["X", "Y", "Z", "psi", "theta", "u", "v", "w", "p_bar", "q", "r"].index(name)] = value
    rng = np.random.default_rng(20240607)
    estimates = []
    try:
        for _ in range(REFITS):
            evaluator.target_states = clean + rng.standard_normal(clean.shape) * sigma
            result = optimise(space, SerialEngine(evaluator), [("truth", TRUE)], REFIT)
            assert result.status == "converged"
            estimates.append(space.to_scaled(result.best.design))
    finally:
        evaluator.target_states = clean
    spread = np.std(np.array(estimates), axis=0, ddof=1)
    np.testing.assert_allclose(spread / crlb, 1.0, atol=0.2)
    assert np.all(np.abs(np.mean(estimates, axis=0) - truth) < 3 * crlb / np.sqrt(REFITS))


def test_an_irrelevant_parameter_is_flagged_flat_and_falls_back(tmp_path, fmu_path):
    """No spin (p_bar0 = 0) and no roll torque: Ixx never enters the motion."""
    scenario = load_scenario(write_synthetic(tmp_path, fmu_path, spin=0.0))
    with CaseEvaluator(scenario, fmu_path) as evaluator:
        space = DesignSpace.for_scenario(scenario)
        report = identify(evaluator, space, TRUE)
        flat = report.identifiability.flat_parameters
        assert flat == ["Ixx"]
        assert report.identifiability.relative_change[1] < 1e-6
        assert report.identifiability.relative_change[0] > 1.0 or report.identifiability.cost == 0
        guess = guess_for(scenario, evaluator, space)
        off = fall_back(report, space, SerialEngine(evaluator), guess, scenario, enabled=False)
        on = fall_back(report, space, SerialEngine(evaluator), guess, scenario, enabled=True)
    rule = {r.parameter: r.value for r in guess.rules}
    assert not off.applied and off.design == TRUE
    assert on.applied and on.design["Ixx"] == pytest.approx(rule["Ixx"], abs=1e-12)
    assert on.design["x_cm"] == pytest.approx(TRUE["x_cm"], abs=1e-3 * 0.25)


def test_report_cost_reuses_the_centre(synthetic):
    scenario, evaluator, space = synthetic
    evaluation, trajectory = evaluator.evaluate_flown(TRUE)
    report = identify(evaluator, space, TRUE, centre=(evaluation, trajectory.values))
    assert report.sensitivity.flown == 2 * len(space.free)
    assert set(report.sensitivity.trajectories) == {"centre", "x_cm+", "x_cm-", "Ixx+", "Ixx-"}
    assert dataclasses.asdict(scenario.objective.weighting)["noise"] is not None
