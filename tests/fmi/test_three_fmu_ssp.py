"""`trajmatch export-ssp` of the three-FMU system, flown by ecos, equals the fmpy master."""

import numpy as np
import pytest

from orchestrator.cli import main
from orchestrator.config.scenario import load_scenario
from orchestrator.matching.evaluation import Evaluator
from rv6dof.frames import STATE_NAMES
from tests.fmi import hosts
from tests.system.test_three_fmu_system import DESIGN, THRUST

TOLERANCE = 1e-9


@pytest.mark.hosts
def test_ecos_flies_the_exported_three_fmu_system_like_the_fmpy_master(ecos_api, tmp_path):
    archive = tmp_path / "thrust.ssp"
    assert main(["export-ssp", str(THRUST), "-o", str(archive),
                 "--set", ",".join(f"{k}={v}" for k, v in DESIGN.items())]) == 0
    scenario = load_scenario(THRUST)
    with Evaluator(scenario) as evaluator:
        flight = evaluator.fly_system(DESIGN)
        n, target = evaluator.n_steps, evaluator.target
    assert flight.ok
    outputs = {"target": list(STATE_NAMES), "candidate": list(STATE_NAMES), "motor": ["thrust"]}
    result = hosts.run_drive({"host": "ecos-ssp", "ssp": str(archive), "parameter_set": "trajmatch",
                              "components": dict.fromkeys(outputs, {}), "step_size": scenario.experiment.step,
                              "steps": n, "outputs": list(STATE_NAMES), "outputs_by_component": outputs},
                             tmp_path)
    expected = {"target": target.states, "candidate": flight.trajectories["candidate"].states,
                "motor": flight.trajectories["motor"].values}
    for component, values in expected.items():
        flown = np.array(result["outputs"][component])
        assert flown.shape == values.shape, component
        scale = np.maximum(np.max(np.abs(values), axis=0), 1e-300)
        assert np.max(np.abs(flown - values) / scale) <= TOLERANCE, component
