"""Any Real parameter of the FMU can be free (issue 18): checked against the modelDescription,
estimated with the mass properties."""

import dataclasses
import re

import numpy as np
import pytest

from orchestrator.cli import main
from orchestrator.config.scenario import load_scenario
from orchestrator.engines.serial import SerialEngine
from orchestrator.errors import InputError
from orchestrator.matching.cases import CaseEvaluator
from orchestrator.matching.design_space import DesignSpace
from orchestrator.matching.optimize import Settings, optimise
from orchestrator.matching.similarity import guess_for

TRUTH = {"m": 10.0, "x_cm": -0.05, "Ixx": 0.62, "I": 5.2, "C_A_scale": 1.05}


def with_free(text: str, free: str, extra_bounds: str = "") -> str:
    text = re.sub(r"  free: \[[^\]]*\]", f"  free: [{free}]", text)
    return text.replace("    I: [3.0, 6.234375]", "    I: [3.0, 6.234375]" + extra_bounds)


def test_an_aero_scale_is_estimated_with_the_mass_properties(scenario_file, tmp_path, native_fmu_path):
    path = tmp_path / "free.yaml"
    path.write_text(with_free(scenario_file.read_text(), "m, x_cm, Ixx, I, C_A_scale",
                              "\n    C_A_scale: [0.8, 1.2]"))
    scenario = load_scenario(path)
    assert scenario.optimization.defaults == {"C_A_scale": 1.0}     # the FMU's start value
    target = scenario.components["target"]
    scenario = dataclasses.replace(scenario, components={
        **scenario.components, "target": dataclasses.replace(target, parameters={**target.parameters, **TRUTH})})
    with CaseEvaluator(scenario, native_fmu_path) as evaluator:
        space = DesignSpace.for_scenario(scenario)
        guess = guess_for(scenario, evaluator, space)
        assert guess.design["C_A_scale"] == 1.0
        settings = dataclasses.replace(Settings.of(scenario.optimization), method="least_squares", max_iterations=100)
        result = optimise(space, SerialEngine(evaluator), [("similarity", guess.design)], settings)
    error = np.abs(space.to_scaled(result.best.design) - space.to_scaled(TRUTH))
    assert result.status == "converged", result.best.message
    assert error.max() <= 1e-5


@pytest.mark.parametrize("name, words", [
    ("aero_database", "must be a Real parameter of the FMU RV6DOF_native.fmu; it is a String"),
    ("altitude", "it is a Real with causality output"),
    ("no_such_thing", "has no variable 'no_such_thing'")])
def test_a_free_name_that_is_no_real_parameter_is_bad_input(scenario_file, tmp_path, capsys, name, words):
    path = tmp_path / "bad.yaml"
    path.write_text(with_free(scenario_file.read_text(), f"m, {name}", f"\n    {name}: [0.0, 1.0]"))
    with pytest.raises(InputError, match=re.escape(f"optimization.free.{name}")):
        load_scenario(path)
    assert main(["similarity", str(path)]) == 2
    error = capsys.readouterr().err
    assert f"optimization.free.{name}" in error and words in error
