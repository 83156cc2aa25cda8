"""The exported SSP in readers other than the project's master:

- fmpy's SSP simulator (fmpy.ssp.simulate_ssp) returns every component's outputs
  (the SSD declares a connector for each), equal to the fmpy master's trajectories;
- the three-FMU thrust system (native vehicle, native thrust law) runs in the ecos
  executable by the very command `trajmatch export-ssp` prints, in an environment
  with no Python at all on the path and no LD_PRELOAD / PYTHONPATH, and in libcosim.
"""

import shlex
import shutil
import subprocess
import zipfile

import numpy as np
import pytest

from orchestrator.cli import main
from orchestrator.config.scenario import load_scenario
from orchestrator.fmi.ssp import fmu_outputs
from orchestrator.matching.evaluation import Evaluator
from rv6dof.frames import STATE_NAMES
from tests.conftest import EXAMPLE
from tests.fmi import hosts, thrust_ssp

DESIGN_ARGUMENTS = ["--set=x_cm=-0.05", "--set=Ixx=0.7", "--set=I=6.2"]


def _parameter_set(archive, folder):
    """The archive's per-component .ssv files as one fmpy ParameterSet with "component." names
    (fmpy.ssp ignores the SSD's parameter bindings; it takes one set for the whole system).
    fmpy.ssp cannot set a String: those must be the FMU's defaults, and are left out."""
    from fmpy.ssp.ssd import ParameterSet, read_ssv

    from rv6dof.interface import DEFAULTS

    with zipfile.ZipFile(archive) as zipped:
        zipped.extractall(folder)
    combined = ParameterSet(name="trajmatch")
    for ssv in sorted((folder / "parameters").glob("*.ssv")):
        for parameter in read_ssv(str(ssv)).parameters:
            if parameter.type == "String":
                assert parameter.value == DEFAULTS[parameter.name], parameter.name
                continue
            parameter.name = f"{ssv.stem}.{parameter.name}"
            if parameter.type == "Boolean":     # fmpy.ssp sets a Boolean to value != 0.0
                parameter.value = 1.0 if parameter.value in (True, "true") else 0.0
            combined.parameters.append(parameter)
    return combined


def test_fmpy_ssp_returns_every_components_outputs_as_the_master_flies_them(native_fmu_path, tmp_path):
    from fmpy.ssp.simulation import simulate_ssp

    archive = tmp_path / "example.ssp"
    assert main(["export-ssp", str(EXAMPLE), "-o", str(archive)] + DESIGN_ARGUMENTS) == 0
    scenario = load_scenario(EXAMPLE)
    design = {**scenario.design("candidate"), "x_cm": -0.05, "Ixx": 0.7, "I": 6.2}
    with Evaluator(scenario) as evaluator:
        target, steps = evaluator.target, evaluator.n_steps
        candidate, ok, _ = evaluator.fly(design)
    assert ok
    step = scenario.experiment.step
    result = simulate_ssp(str(archive), stop_time=steps * step - step / 2, step_size=step,
                          parameter_set=_parameter_set(archive, tmp_path / "unpacked"))
    outputs = [name for name, _ in fmu_outputs(native_fmu_path)]
    assert len(outputs) == 34
    for component in ("target", "candidate"):
        assert {f"{component}.{name}" for name in outputs} <= set(result.dtype.names), component
    # fmpy.ssp records each step's outputs against the step's start time: row k is t_(k+1)
    for component, states in (("target", target.states), ("candidate", candidate.states)):
        flown = np.column_stack([result[f"{component}.{name}"] for name in STATE_NAMES])
        assert flown.shape == (steps, len(STATE_NAMES)), component
        assert np.array_equal(flown, states[1:]), component


@pytest.mark.hosts
def test_the_thrust_ssp_runs_in_ecos_exactly_as_export_ssp_prints_without_python(ecos_cli, tmp_path, capsys):
    archive = tmp_path / "thrust.ssp"
    thrust_ssp.export(archive)
    (hint,) = [line for line in capsys.readouterr().out.splitlines() if line.startswith("run it: ")]
    command = hint.removeprefix("run it: ")
    with zipfile.ZipFile(archive) as zipped:
        packed = [n for n in zipped.namelist() if n.endswith(".fmu")]
    assert packed == ["resources/RV6DOF_native.fmu", "resources/ThrustLaw_native.fmu"]
    # a PATH with ecos and the system's programs only: no Python interpreter or libpython preloaded
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    (bin_dir / "ecos").symlink_to(ecos_cli)
    env = {"PATH": f"{bin_dir}:/usr/bin:/bin", "HOME": str(tmp_path), "TMPDIR": str(tmp_path)}
    assert shutil.which("python3", path=str(bin_dir)) is None
    done = subprocess.run(shlex.split(command), capture_output=True, text=True, timeout=900, env=env,
                          cwd=str(tmp_path))
    assert done.returncode == 0 and "[error]" not in done.stdout and "[warning]" not in done.stdout, \
        done.stdout[-3000:] + done.stderr[-3000:]
    _, flight, n, target = thrust_ssp.flown_by_the_master()
    assert flight.ok
    _, columns = hosts.read_ecos_csv(tmp_path / f"{archive.stem}.csv")
    expected = {"target": target.states, "candidate": flight.trajectories["candidate"].states}
    for component, values in expected.items():
        for index, state in enumerate(STATE_NAMES):     # ecos writes "%f"
            assert columns[component][state][:n + 1] == ["%f" % v for v in values[:, index]], (component, state)
    thrust = flight.trajectories["motor"].values[:, 0]
    assert columns["motor"]["thrust"][:n + 1] == ["%f" % v for v in thrust]
    assert np.max(thrust) > 0.0


LIBCOSIM_STATES = 1e-9
"""libcosim's time is integer nanoseconds: its step sizes differ from 0.005 s in the last bits (2e-11 seen)."""
LIBCOSIM_THRUST = 5e-3
"""libcosim transfers every connection after the step (the law sees the vehicle's outputs one step
late, where the project's master and ecos pass them in dependency order): 1.5e-3 of the largest thrust seen."""


@pytest.mark.hosts
def test_libcosim_flies_the_native_thrust_ssp(tmp_path):
    """libcosim (in a Python host here, but loading only native FMUs) flies the exported system."""
    archive = tmp_path / "thrust.ssp"
    thrust_ssp.export(archive)
    scenario, flight, n, target = thrust_ssp.flown_by_the_master()
    result = thrust_ssp.drive("libcosim-ssp", archive, scenario, n, tmp_path)
    expected = {"target": target.states, "candidate": flight.trajectories["candidate"].states,
                "motor": flight.trajectories["motor"].values}
    for component, values in expected.items():
        flown = np.array(result["outputs"][component])        # libcosim's rows start after step 1
        scale = np.maximum(np.max(np.abs(values), axis=0), 1e-300)
        assert flown.shape == values[1:].shape, component
        deviation = np.max(np.abs(flown - values[1:]) / scale)
        assert deviation <= (LIBCOSIM_THRUST if component == "motor" else LIBCOSIM_STATES), (component, deviation)

