"""J, the similarity rules, SLSQP and constraints on the shipped example."""

from pathlib import Path

import numpy as np
import pytest

from orchestrator.config.scenario import load_scenario
from orchestrator.engines.serial import SerialEngine
from orchestrator.matching.cases import CaseEvaluator
from orchestrator.matching.design_space import DesignSpace
from orchestrator.matching.optimize import Settings, _Objective, optimise
from orchestrator.matching.similarity import similarity_guess

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "models" / "scenarios" / "example.yaml"
X_MAX_SQ = 0.125**2


@pytest.fixture(scope="module")
def scenario():
    return load_scenario(EXAMPLE)


@pytest.fixture(scope="module")
def evaluator(scenario, fmu_path):
    with CaseEvaluator(scenario, fmu_path) as evaluator:
        yield evaluator


@pytest.fixture(scope="module")
def space(scenario):
    return DesignSpace.from_config(scenario.optimization, scenario.fmu_parameters("candidate"))


@pytest.fixture(scope="module")
def guess(scenario, evaluator, space):
    return similarity_guess(scenario, space, evaluator.target, Path(evaluator.session.unzipped) / "resources")


FULL_WEIGHT = {"m": 149.96, "x_cm": 0.0, "Ixx": 2.56, "I": 22.477}


def test_target_stops_at_first_grid_point_below_the_window(evaluator, scenario):
    altitude = evaluator.target.channel("altitude")
    floor = scenario.experiment.stop_altitude_m
    assert altitude[-1] <= floor < altitude[-2]
    np.testing.assert_array_equal(evaluator.target.times, np.arange(len(altitude)) * 0.01)


def test_J_is_zero_when_the_candidate_is_the_target(evaluator):
    evaluation = evaluator.evaluate(FULL_WEIGHT)
    assert evaluation.ok
    assert evaluation.J == 0.0 and evaluation.epsilon == 0.0


@pytest.mark.parametrize("name", ["Ixx", "I", "x_cm", "m"])
def test_J_grows_with_a_parameter_offset(evaluator, name):
    offsets = (0.01, 0.02, 0.04)
    scores = []
    for offset in offsets:
        design = dict(FULL_WEIGHT)
        design[name] = design[name] + offset if name == "x_cm" else design[name] * (1 + offset)
        scores.append(evaluator.evaluate(design).J)
    assert 0.0 < scores[0] < scores[1] < scores[2]


def test_similarity_guess_follows_each_rule(guess, evaluator, scenario):
    design = guess.design
    assert design["m"] == 14.996                                        # mass at its upper bound
    assert design["I"] == pytest.approx(6.0 + design["m"] * X_MAX_SQ, rel=1e-14)   # I at I_max(m)
    x_cp_low = evaluator.target.channel("x_cp")[-1]
    assert guess.x_cp_low == x_cp_low
    assert design["x_cm"] == pytest.approx(x_cp_low + scenario.min_static_margin * 1.52, abs=1e-15)
    ratio = 2.56 / 22.477
    i_cm = design["I"] - design["m"] * design["x_cm"] ** 2
    assert design["Ixx"] == pytest.approx(ratio * i_cm, rel=1e-14)     # matched inertia ratio
    assert 0.5 <= design["Ixx"] <= 0.8
    by_equation = {r.equation: r for r in guess.ratios}
    assert by_equation["13"].matched
    assert by_equation["14-16"].median == pytest.approx(10.0, rel=1e-12)
    assert not by_equation["14-16"].matched


def test_similarity_guess_clips_to_bounds_and_honours_the_margin(scenario, evaluator, space):
    from dataclasses import replace

    stable = replace(scenario, min_static_margin=0.02)
    guess = similarity_guess(stable, space, evaluator.target, Path(evaluator.session.unzipped) / "resources")
    assert guess.design["x_cm"] == pytest.approx(guess.x_cp_low + 0.02 * 1.52, abs=1e-15)
    far_aft = replace(scenario, min_static_margin=-1.0)
    guess = similarity_guess(far_aft, space, evaluator.target, Path(evaluator.session.unzipped) / "resources")
    assert guess.design["x_cm"] == -0.125                               # clipped to the aft bound


def test_slsqp_reduces_J_from_the_guess_and_keeps_I_within_its_mass_bounds(evaluator, space, guess, scenario):
    result = optimise(space, SerialEngine(evaluator), [("similarity", guess.design)],
                      Settings(penalty=1e3, ftol=1e-6, max_iterations=6,
                               fd_step=scenario.optimization.finite_difference_step))
    best = result.best
    assert best.J < 0.6 * evaluator.evaluate(guess.design).J
    for entry in result.history:
        d = entry.design
        assert 3.0 + d["m"] * X_MAX_SQ - 1e-9 <= d["I"] <= 6.0 + d["m"] * X_MAX_SQ + 1e-9
        assert 0.0 <= d["m"] <= 14.996 + 1e-12 and 0.5 - 1e-12 <= d["Ixx"] <= 0.8 + 1e-12
    assert "I_upper (upper)" in best.active


def test_rejected_candidate_is_reported_and_scored_as_the_penalty(evaluator, space):
    bad = {"m": 14.0, "x_cm": 0.7, "Ixx": 0.6, "I": 6.2}                 # I - m x_cm^2 < 0
    evaluation = evaluator.evaluate(bad)
    assert not evaluation.ok
    assert "I - m x_cm^2" in evaluation.message
    objective = _Objective(space, SerialEngine(evaluator), penalty=1234.5, fd_step=1e-4)
    z = (np.array([bad[p] for p in space.free]) - space.lower) / space.span
    assert objective.value(z) == 1234.5
    assert evaluator.evaluate(FULL_WEIGHT).J == 0.0                     # the run goes on


def test_a_design_leaving_the_domain_is_a_failure_not_a_crash(evaluator):
    evaluation = evaluator.evaluate({"m": 14.996, "x_cm": 0.0, "Ixx": 0.6, "I": 6.2},
                                    overrides={"theta0": np.radians(89.4), "q0": 2.0})
    assert not evaluation.ok and "singularity" in evaluation.message
