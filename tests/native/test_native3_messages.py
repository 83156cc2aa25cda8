"""Every message of the FMI 3 FMU names the FMI 3 function the host called (issue "reliability
round 4", item 33a): the model's substep cap once said "fmi2DoStep" in build/RV6DOF_native3.fmu.
The FMI 2 FMU keeps the fmi2 names (the Python FMU's words, tests/native/test_native_twin.py)."""

import re
import zipfile
from pathlib import Path

import pytest
from fmpy import extract, read_model_description

from orchestrator.builds.products import NATIVE3_VEHICLE, ensure
from orchestrator.fmi.fmi2_log import LogRoute
from tests.native.state_corruption import call as _status

NATIVE = Path(__file__).resolve().parents[2] / "fmu_src" / "native"
FMI_DISCARD, FMI_ERROR = 2, 3   # fmi2 and fmi3 alike


def _cap(function: str) -> str:
    return (f"{function}: communication step size 1000.0 s needs more than 100000 substeps of max_step = "
            "1e-06 s (the cap per doStep): not integrated; take shorter communication steps")


@pytest.fixture(scope="module")
def native3_path() -> Path:
    return ensure(NATIVE3_VEHICLE).path


def _fmi3(path: Path, name: str, messages: list):
    """An instantiated FMU3Slave whose messages go to `messages` as (status, text); its value references."""
    from fmpy.fmi3 import FMU3Slave

    description = read_model_description(str(path))
    slave = FMU3Slave(guid=description.guid, unzipDirectory=extract(str(path)), modelIdentifier=NATIVE3_VEHICLE.name,
                      instanceName=name)
    slave.instantiate(loggingOn=True, logMessage=lambda _e, status, _c, text: messages.append((status, text.decode())))
    return slave, {v.name: v.valueReference for v in description.modelVariables}


def test_the_substep_cap_names_fmi3_do_step(native3_path):
    messages: list = []
    slave, vr = _fmi3(native3_path, "three", messages)
    slave.setFloat64([vr["max_step"]], [1e-6])
    slave.enterInitializationMode(startTime=0.0)
    slave.exitInitializationMode()
    assert _status(slave.doStep, 0.0, 1000.0) == FMI_DISCARD   # as the FMI 2 twin
    assert _status(slave.doStep, 0.0, 0.01) == 0               # shorter steps fly on
    slave.freeInstance()
    assert messages == [(FMI_ERROR, "three: " + _cap("fmi3DoStep"))]


def test_the_fmi2_fmu_still_names_fmi2_do_step(native_fmu_path):
    from fmpy.fmi2 import FMU2Slave

    description = read_model_description(str(native_fmu_path))
    vr = {v.name: v.valueReference for v in description.modelVariables}
    messages: list = []
    route = LogRoute(lambda _name, status, _category, text: messages.append((status, text.decode())))
    slave = FMU2Slave(guid=description.guid, unzipDirectory=extract(str(native_fmu_path)),
                      modelIdentifier=description.coSimulation.modelIdentifier, instanceName="two")
    slave.instantiate(loggingOn=True, callbacks=route.callbacks)
    slave.setReal([vr["max_step"]], [1e-6])
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    assert _status(slave.doStep, 0.0, 1000.0) == FMI_DISCARD
    slave.freeInstance()
    assert messages == [(FMI_ERROR, "two: " + _cap("fmi2DoStep"))]


def test_no_fmi3_message_names_an_fmi2_function(native3_path, tmp_path):
    """Every refusal a host can meet in the FMI 3 FMU: the substep cap, bad doStep arguments, a
    refused set and get, a call out of its phase, an unsupported function, FMU states refused at
    set (its aero database gone) and at de-serialisation, and a stopped instance."""
    messages: list = []
    slave, vr = _fmi3(native3_path, "three", messages)
    fresh, _ = _fmi3(native3_path, "fresh", messages)
    database = tmp_path / "database.txt"
    with zipfile.ZipFile(native3_path) as archive:
        database.write_bytes(archive.read("resources/example_sphere_cone.txt"))
    slave.setFloat64([vr["max_step"]], [1e-6])
    slave.setString([vr["aero_database"]], [str(database)])
    slave.enterInitializationMode(startTime=0.0)
    slave.exitInitializationMode()
    database.unlink()                               # a state needing it cannot be restored elsewhere
    assert _status(slave.doStep, 0.0, 1000.0) == FMI_DISCARD
    state = slave.getFMUState()
    calls = [(slave.doStep, 0.5, 0.01), (slave.doStep, 0.0, -1.0), (slave.setFloat64, [vr["m"]], [1.0]),
             (slave.getFloat64, [9999]), (slave.setFloat64, [9999], [1.0]),
             (slave.setBoolean, [vr["inverse_square_gravity"]], [True]), (slave.setString, [vr["earth"]], ["x"]),
             (slave.enterInitializationMode,), (slave.getInt32, [0]), (slave.enterStepMode,),
             (fresh.setFMUState, state), (slave.deserializeFMUState, bytes(100))]
    for call, *args in calls:
        assert _status(call, *args) == FMI_ERROR, call
    slave.freeFMUState(state)
    slave.reset()
    slave.setFloat64([vr["m"]], [0.0])
    slave.enterInitializationMode(startTime=0.0)
    slave.exitInitializationMode()
    assert _status(slave.doStep, 0.0, 0.01) == FMI_DISCARD
    slave.freeInstance()
    fresh.freeInstance()
    texts = [text for _, text in messages]
    assert len(texts) >= len(calls) + 3
    assert [text for text in texts if "fmi2" in text] == []
    assert "three: " + _cap("fmi3DoStep") in texts


def test_no_message_of_the_shared_c_sources_names_an_fmi_function():
    """The model files and the state envelope serve both layers: an FMI function in their
    messages comes from the layer (an argument), never from a string literal of theirs."""
    token = re.compile(r"/\*.*?\*/|//[^\n]*|'(?:[^'\\\n]|\\.)+'|(\"(?:[^\"\\\n]|\\.)*\")", re.S)
    shared = [p for p in sorted(NATIVE.rglob("*.[ch]"))
              if p.name not in ("fmi2Functions.c", "fmi3Functions.c")]
    assert len(shared) > 30
    literals = [(p.name, text) for p in shared for text in token.findall(p.read_text()) if text]
    assert len(literals) > 300   # string literals, found past comments and character literals
    named = [(name, text) for name, text in literals if re.search(r"fmi[23][A-Z]", text)]
    assert named == []


def test_event_mode_is_refused_at_instantiation_naming_why(native3_path):
    """The FMU declares hasEventMode="false": an importer asking for event mode gets no instance
    (fmi3InstantiateCoSimulation returns NULL) and one message saying why. Before the fix the
    instance was made and failed later, in fmi3UpdateDiscreteStates."""
    from fmpy.fmi3 import FMU3Slave

    description = read_model_description(str(native3_path))
    messages: list = []
    slave = FMU3Slave(guid=description.guid, unzipDirectory=extract(str(native3_path)),
                      modelIdentifier=NATIVE3_VEHICLE.name, instanceName="events")
    with pytest.raises(Exception, match="Failed to instantiate FMU"):
        slave.instantiate(eventModeUsed=True,
                          logMessage=lambda _e, status, _c, text: messages.append((status, text.decode())))
    assert slave.component is None
    assert messages == [(FMI_ERROR, "fmi3InstantiateCoSimulation: eventModeUsed is true, and this FMU has no "
                                    "event mode (hasEventMode=\"false\"): co-simulation in step mode only")]
    slave.instantiate(eventModeUsed=False)          # the same call without event mode makes an instance
    assert slave.component
    slave.freeInstance()
