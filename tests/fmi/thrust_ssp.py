"""The three-FMU thrust system (tests/system/test_three_fmu_system.py) as `trajmatch export-ssp`
writes it, and as the project's master flies it: what each SSP reader is held against."""

from pathlib import Path

from orchestrator.cli import main
from orchestrator.config.scenario import load_scenario
from orchestrator.matching.evaluation import Evaluator
from rv6dof.frames import STATE_NAMES
from tests.fmi import hosts
from tests.system.test_three_fmu_system import DESIGN, THRUST


def export(archive: Path) -> None:
    """`trajmatch export-ssp` of the system at DESIGN into `archive`."""
    assert main(["export-ssp", str(THRUST), "-o", str(archive),
                 "--set", ",".join(f"{k}={v}" for k, v in DESIGN.items())]) == 0


def flown_by_the_master():
    """(scenario, the system's flight at DESIGN, its number of steps, the target's trajectory)."""
    scenario = load_scenario(THRUST)
    with Evaluator(scenario) as evaluator:
        return scenario, evaluator.fly_system(DESIGN), evaluator.n_steps, evaluator.target


def drive(host: str, archive: Path, scenario, steps: int, workdir: Path) -> dict:
    """tests/fmi/drive.py flying the archive in an SSP host (ecos-ssp, libcosim-ssp) `steps` steps:
    its report, with every component's outputs (the states; the motor's thrust)."""
    outputs = {"target": list(STATE_NAMES), "candidate": list(STATE_NAMES), "motor": ["thrust"]}
    return hosts.run_drive({"host": host, "ssp": str(archive), "parameter_set": "trajmatch",
                            "components": dict.fromkeys(outputs, {}), "step_size": scenario.experiment.step,
                            "steps": steps, "outputs": list(STATE_NAMES), "outputs_by_component": outputs},
                           workdir)
