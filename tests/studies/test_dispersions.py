"""The robustness section: parsed with the scenario, with key paths (orchestrator.config.robustness);
reproducible samples (orchestrator.studies.sampling)."""

import math

import numpy as np
import pytest

from orchestrator.config.scenario import load_scenario
from orchestrator.errors import InputError
from orchestrator.matching.cases import Case
from orchestrator.studies.sampling import sample, second_design, variates

DESIGN = {"m": 14.996, "x_cm": 0.05, "Ixx": 0.7, "I": 6.2}


def with_section(scenario_file, tmp_path, section: str):
    text = scenario_file.read_text().split("\nrobustness:")[0] + "\n" + section
    path = tmp_path / "scenario.yaml"
    path.write_text(text)
    return load_scenario(path)


def test_every_problem_is_reported_with_its_key_path(scenario_file, tmp_path):
    with pytest.raises(InputError) as caught:
        with_section(scenario_file, tmp_path, """
robustness:
  samples: 0
  colour: blue
  dispersions:
    x_cm: {distribution: triangular, half_width: 0.2}
    Ixx: {distribution: uniform, sigma: 0.05}
    speed_m_s: {distribution: normal, sigma: -1.0, applies_to: candidate}
    wind: {distribution: normal, sigma: 1.0}
  second_design: {x_cm: -2.0}
""")
    text = str(caught.value)
    for expected in ("robustness.samples: 0 must be >= 1", "robustness.colour: unknown key",
                     "robustness.dispersions.x_cm.distribution: 'triangular' must be one of",
                     "robustness.dispersions.Ixx.sigma: not used by a uniform distribution",
                     "robustness.dispersions.Ixx.half_width: missing",
                     "robustness.dispersions.speed_m_s.sigma: -1.0 must be >= 0",
                     "robustness.dispersions.speed_m_s.applies_to: 'candidate' must be one of both",
                     "robustness.dispersions.wind: unknown key",
                     "robustness.second_design.x_cm: -2.0 must be > -1"):
        assert expected in text


def test_missing_section_is_bad_input(scenario_file, tmp_path):
    scenario = with_section(scenario_file, tmp_path, "")
    with pytest.raises(InputError, match="robustness: missing"):
        scenario.robustness_section()


def test_sample_values_follow_the_stated_distributions(scenario_file, tmp_path):
    scenario = with_section(scenario_file, tmp_path, """
robustness:
  dispersions:
    x_cm: {distribution: uniform, half_width: 0.2, relative: true}
    flight_path_angle_deg: {distribution: normal, sigma: 0.1}
    density_scale: {distribution: normal, sigma: 0.05}
    C_m_scale: {distribution: uniform, half_width: 0.03}
""")
    robustness = scenario.robustness_section()
    draws = [sample(robustness, scenario, DESIGN, i, seed=3) for i in range(400)]
    x_cm = np.array([d.case.design["x_cm"] for d in draws])
    assert np.all(np.abs(x_cm - 0.05) <= 0.2 * 0.05) and np.ptp(x_cm) > 0.015
    gamma = np.array([d.case.start["flight_path_angle"] for d in draws])
    assert abs(np.degrees(gamma).std() - 0.1) < 0.015       # 400 samples: sigma within ~15 %
    first = draws[0]
    assert set(first.case.start) == {"flight_path_angle"}
    assert set(first.case.shared) == {"density_scale"}       # environment: both vehicles
    assert set(first.case.candidate) == {"C_m_scale"}        # aero scales: the candidate
    assert first.values["flight_path_angle_deg"] == pytest.approx(math.degrees(gamma[0]), rel=1e-12)


def test_a_sample_depends_on_seed_and_index_only(scenario, tmp_path):
    robustness = scenario.robustness_section()
    again = [sample(robustness, scenario, DESIGN, i, seed=11) for i in (7, 3, 5)]
    forward = {i: sample(robustness, scenario, DESIGN, i, seed=11) for i in range(8)}
    for s in again:
        assert s == forward[s.index]
    assert sample(robustness, scenario, DESIGN, 3, seed=12) != forward[3]


def test_adding_a_dispersion_keeps_the_others_draws(scenario_file, tmp_path):
    one = with_section(scenario_file, tmp_path, """
robustness:
  dispersions:
    I: {distribution: uniform, half_width: 0.05, relative: true}
""")
    u_one = variates(one.robustness_section(), 4, seed=0)
    two = with_section(scenario_file, tmp_path, """
robustness:
  dispersions:
    x_cm: {distribution: uniform, half_width: 0.2, relative: true}
    I: {distribution: uniform, half_width: 0.05, relative: true}
""")
    u_two = variates(two.robustness_section(), 4, seed=0)
    assert u_two[1] == u_one[0]


def test_second_design_moves_the_nominal(scenario):
    moved = second_design(scenario.robustness_section(), DESIGN)
    assert moved == {"m": 14.996, "x_cm": 0.05 * 0.8, "Ixx": 0.7 * 0.95, "I": 6.2 * 0.95}


def test_case_conditions_make_the_target_scenario(scenario):
    case = Case(design=DESIGN, start={"speed": 6990.0}, shared={"density_scale": 1.1})
    variant = case.scenario_for(scenario)
    assert variant.initial_state.speed == 6990.0
    assert variant.fmu_parameters("target")["density_scale"] == 1.1
    assert variant.fmu_parameters("candidate")["u0"] < scenario.fmu_parameters("candidate")["u0"]
    assert Case(design=DESIGN).scenario_for(scenario) is scenario
