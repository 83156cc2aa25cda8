"""build/RV6DOF_native3.fmu, the FMI 3.0 twin of build/RV6DOF_native.fmu: valid, the same
variables, equal to the FMI 2 FMU bit for bit in fmpy and in the orchestrator, FMU state,
refusals with the FMI 2 FMU's messages, and every fmi3* function exported."""

import re
import subprocess
import zipfile
from xml.etree import ElementTree

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu

from orchestrator.builds.native import time_value_reference
from orchestrator.builds.package import platforms_of, validate
from orchestrator.builds.products import NATIVE3_VEHICLE, ensure
from orchestrator.builds.toolchains import TARGETS, fmi_header_dir
from orchestrator.config.scenario import load_scenario
from orchestrator.matching.evaluation import Evaluator
from orchestrator.paths import FMU_KINDS
from rv6dof.interface import OBSERVATION_OUTPUTS, STATE_OUTPUTS, VALUE_REFERENCES, VARIABLES
from tests.conftest import EXAMPLE, in_ci

OUTPUTS = [v.name for v in STATE_OUTPUTS + OBSERVATION_OUTPUTS]
VARIABLES_BY_NAME = {v.name: v for v in VARIABLES}


@pytest.fixture(scope="module")
def native3_path():
    return ensure(NATIVE3_VEHICLE).path


def test_fmpy_validate_is_clean_and_the_variables_are_the_fmi2_twins(native3_path, native_fmu_path):
    assert validate(native3_path) == []
    fmi3, fmi2 = read_model_description(str(native3_path)), read_model_description(str(native_fmu_path))
    assert fmi3.fmiVersion == "3.0" and fmi3.coSimulation.modelIdentifier == NATIVE3_VEHICLE.name
    types = {"Real": "Float64", "Boolean": "Boolean", "String": "String"}
    expected = [(v.name, v.valueReference, types[v.type], v.causality,
                 v.variability if v.type == "Real" or v.causality == "parameter" else "discrete", v.unit)
                for v in fmi2.modelVariables]
    found = [(v.name, v.valueReference, v.type, v.causality, v.variability, v.unit)
             for v in fmi3.modelVariables if v.causality != "independent"]
    assert found == expected
    # starts: the interface's defaults exactly (FMI 2 writes them with 16 digits, as pythonfmu does);
    # outputs have none (calculated, tests/fmi/test_model_structure.py)
    starts = {v.name: v.start for v in fmi3.modelVariables if v.causality not in ("independent", "output")}
    assert {k: float(v) if isinstance(VARIABLES_BY_NAME[k].default, float) else v for k, v in starts.items()} == \
        {v.name: v.default if v.kind != "Boolean" else ("true" if v.default else "false") for v in VARIABLES
         if v.causality != "output"}
    assert {v.start for v in fmi3.modelVariables if v.causality == "output"} == {None}
    (time,) = [v for v in fmi3.modelVariables if v.causality == "independent"]
    assert (time.name, time.valueReference, time.unit) == ("time", time_value_reference(), "s")
    assert time.valueReference == len(VARIABLES)


def test_the_time_value_reference_is_generated_and_collides_with_no_variable(native3_path):
    """The model's variables moved when parameters were added (body_*, atmosphere): `time` follows
    them, in the modelDescription and in the layer's generated fmi3_config.h alike."""
    description = read_model_description(str(native3_path))
    references = [v.valueReference for v in description.modelVariables]
    assert len(set(references)) == len(references)
    (time,) = [v for v in description.modelVariables if v.name == "time"]
    assert time.valueReference == max(VALUE_REFERENCES.values()) + 1 == len(VARIABLES)
    with zipfile.ZipFile(native3_path) as archive:
        config = archive.read("sources/fmi3_config.h").decode()
    assert re.findall(r"#define FMI3_TIME_VALUE_REFERENCE (\d+)u", config) == [str(time.valueReference)]


def test_the_fmu_holds_a_binary_for_every_installed_compiler_and_its_build_description(native3_path):
    expected = [t.fmi3 for t in TARGETS if t.command() is not None]
    if in_ci():
        assert expected == ["x86_64-linux", "x86_64-windows", "x86_64-darwin", "aarch64-linux", "aarch64-darwin"]
    assert sorted(platforms_of(native3_path)) == sorted(expected)
    with zipfile.ZipFile(native3_path) as archive:
        build = ElementTree.fromstring(archive.read("sources/buildDescription.xml"))
        packed = sorted(n.removeprefix("sources/") for n in archive.namelist()
                        if n.startswith("sources/") and n.endswith(".c"))
    listed = sorted(f.get("name") for f in build.iter("SourceFile"))
    assert listed == packed and "fmi3Functions.c" in listed and "fmi2Functions.c" not in listed


def test_every_fmi3_function_is_exported_and_nothing_else(native3_path, tmp_path):
    header = (fmi_header_dir() / "fmi3Functions.h").read_text()
    declared = set(re.findall(r"^FMI3_Export\s+\w+TYPE\s+(fmi3\w+);", header, flags=re.M))
    assert len(declared) == 75
    with zipfile.ZipFile(native3_path) as archive:
        binary = tmp_path / "RV6DOF_native3.so"
        binary.write_bytes(archive.read(f"binaries/x86_64-linux/{NATIVE3_VEHICLE.name}.so"))
    text = subprocess.run(["nm", "-D", "--defined-only", str(binary)], capture_output=True, text=True,
                          check=True).stdout
    assert {line.split()[-1] for line in text.splitlines() if line.split()[1] == "T"} == declared


def _target_parameters():
    return load_scenario(EXAMPLE).fmu_parameters("target")


@pytest.mark.parametrize("case", ["target", "light_thrust_round"])
def test_simulate_fmu_of_the_fmi3_fmu_equals_the_fmi2_twin_bit_for_bit(case, native3_path, native_fmu_path):
    start = _target_parameters()
    if case != "target":
        start.update(m=14.9843, x_cm=-0.125, Ixx=0.5996, I=6.2341, thrust=1500.0, earth="wgs84",
                     latitude0=0.5, longitude0=-1.0)
    options = dict(stop_time=15.0, step_size=0.01, output_interval=0.01, output=OUTPUTS, start_values=start,
                   validate=True)
    fmi2, fmi3 = simulate_fmu(str(native_fmu_path), **options), simulate_fmu(str(native3_path), **options)
    assert len(fmi2) == len(fmi3) == 1501
    for name in ["time", *OUTPUTS]:
        assert np.array_equal(fmi2[name], fmi3[name]), name


def test_the_orchestrator_flies_native3_like_native(native_fmu_path, native3_path):
    assert FMU_KINDS["native3"].resolve() == native3_path.resolve()
    scenario = load_scenario(EXAMPLE)
    design = {**scenario.design("candidate"), "x_cm": -0.05}
    flights = []
    for fmu in (native_fmu_path, native3_path):
        with Evaluator(scenario, fmu) as evaluator:
            candidate, ok, message = evaluator.fly(design)
            assert ok, message
            flights.append((evaluator.target.values, candidate.values))
    assert np.array_equal(flights[0][0], flights[1][0]) and np.array_equal(flights[0][1], flights[1][1])


def test_fmu_state_and_refusals_in_fmi3(native3_path):
    from fmpy import extract
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi3 import FMU3Slave

    description = read_model_description(str(native3_path))
    vr = {v.name: v.valueReference for v in description.modelVariables}
    messages = []
    slave = FMU3Slave(guid=description.guid, unzipDirectory=extract(str(native3_path)),
                      modelIdentifier=NATIVE3_VEHICLE.name, instanceName="three")
    slave.instantiate(loggingOn=True, logMessage=lambda _e, status, _c, text: messages.append((status, text.decode())))
    states = [vr[v.name] for v in STATE_OUTPUTS]
    slave.enterInitializationMode(startTime=0.0)
    slave.exitInitializationMode()
    for n in range(300):
        slave.doStep(n * 0.01, 0.01)
    saved = slave.getFMUState()
    at_300 = slave.getFloat64(states + [vr["time"]])
    assert at_300[-1] == 299 * 0.01 + 0.01        # time: the last communication point reached
    for n in range(300, 600):
        slave.doStep(n * 0.01, 0.01)
    end = slave.getFloat64(states)
    serialized = slave.serializeFMUState(saved)
    slave.setFMUState(slave.deserializeFMUState(serialized))
    assert slave.getFloat64(states + [vr["time"]]) == at_300
    for n in range(300, 600):
        slave.doStep(n * 0.01, 0.01)
    assert slave.getFloat64(states) == end
    slave.reset()
    slave.setFloat64([vr["m"]], [0.0])
    slave.enterInitializationMode(startTime=0.0)
    slave.exitInitializationMode()                     # OK: the problem is logged, steps are refused
    with pytest.raises(FMICallException) as refusal:
        slave.doStep(0.0, 0.01)
    assert refusal.value.status == 2                   # fmi3Discard
    errors = [text for level, text in messages if level == 3]
    assert "three: parameter m = 0.0 must be >= 1e-06 kg" in errors
    assert any(text.startswith("three: refusing to step at t = 0.0 s: ") for text in errors)
    slave.freeInstance()



def test_a_scenario_and_the_command_line_name_native3(tmp_path, native3_path, native_fmu_path):
    from orchestrator.cli import main
    from orchestrator.io.trajectories import read_trajectories_csv

    text = EXAMPLE.read_text().replace("../vehicles/", f"{EXAMPLE.parents[1] / 'vehicles'}/")
    variant = tmp_path / "example3.yaml"
    variant.write_text(text.replace("  fmu: native ", "  fmu: native3 ", 1))
    assert load_scenario(variant).fmu.resolve() == native3_path.resolve()
    assert main(["simulate", str(variant), "-o", str(tmp_path / "three"), "--set=x_cm=-0.05"]) == 0
    assert main(["simulate", str(EXAMPLE), "--fmu", "native", "-o", str(tmp_path / "two"), "--set=x_cm=-0.05"]) == 0
    three, two = read_trajectories_csv(tmp_path / "three" / "trajectories.csv"), \
        read_trajectories_csv(tmp_path / "two" / "trajectories.csv")
    assert np.array_equal(three[0], two[0])
    assert all(np.array_equal(three[1][name], two[1][name]) for name in two[1])


def test_fmi3_do_step_only_at_the_instances_time(native3_path):
    """As the FMI 2 twin (issue 17 item 8): a doStep at NaN, inf, 1e300 or away from where the last
    step ended is refused (fmi3Error, logged) and leaves the instance's time; once NaN became the time."""
    import math

    from fmpy import extract
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi3 import FMU3Slave

    description = read_model_description(str(native3_path))
    time_vr = next(v.valueReference for v in description.modelVariables if v.name == "time")
    messages = []
    slave = FMU3Slave(guid=description.guid, unzipDirectory=extract(str(native3_path)),
                      modelIdentifier=NATIVE3_VEHICLE.name, instanceName="clock")
    slave.instantiate(logMessage=lambda _e, status, _c, text: messages.append((status, text.decode())))
    slave.enterInitializationMode(startTime=0.0)
    slave.exitInitializationMode()
    slave.doStep(0.0, 0.01)
    for start in (math.nan, math.inf, 1e300, 5.0, 0.0):
        with pytest.raises(FMICallException) as refusal:
            slave.doStep(start, 0.01)
        assert refusal.value.status == 3
        assert slave.getFloat64([time_vr]) == [0.01]
    assert ("clock: fmi3DoStep: currentCommunicationPoint nan s is not this instance's time 0.01 s (the start "
            "time, or where the last step ended; |t| <= 1e+12 s)") in [text for _, text in messages]
    slave.doStep(0.01, 0.01)                           # where the last step ended: flies on
    assert slave.getFloat64([time_vr]) == [0.02]
    slave.freeInstance()

