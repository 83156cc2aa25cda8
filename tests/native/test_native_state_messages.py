"""Why an FMU state is refused, in the refusal itself (issue "reliability round 4", item 33b).

Once a live state set into a fresh instance logged "fmi2SetFMUstate: the FMU state was not
restored (the instance is unchanged)" and nothing of why. Each reason a host can meet without
forging bytes, in both native FMUs (FMI 2 and FMI 3): a table the state's parameters name does
not load in this instance, or holds other contents than when the state was taken (the file
changed since, or another copy of the FMU has other tables), a state of another model (the
thrust law's, same layer), of the other FMI layer, or of another build (its format version).
A state names its tables by their contents (issue 30): it restores into a fresh instance, or
one initialised with other tables, on the tables its own parameters name
(tests/native/test_state_handover.py flies it on). Forged and corrupted states:
tests/native/test_native_state.py.
"""

import functools
import shutil
import struct
from ctypes import byref
from pathlib import Path

import pytest
from fmpy import extract, read_model_description

from orchestrator.builds.products import NATIVE3_VEHICLE, NATIVE_THRUST_LAW, ensure
from tests.native.state_corruption import call as _status

FMI_ERROR = 3   # fmi2Error and fmi3Error
STEP = 0.01
NOT_RESTORED = "the FMU state was not restored (the instance is unchanged): "
VERSION_OFFSET = 4   # rv_state_header: unsigned magic, then unsigned version (state_envelope.h)


@functools.cache
def _extracted(fmu: Path):
    """The FMU's model description and its folder, extracted once per test run."""
    return read_model_description(str(fmu)), extract(str(fmu))


class Fmi2:
    """One FMI 2.0 instance on fmpy's FMU2Slave, its messages into `messages`."""

    set_function, deserialize_function = "fmi2SetFMUstate", "fmi2DeSerializeFMUstate"

    def __init__(self, fmu: Path, name: str, messages: list, folder: str | None = None):
        """folder: where the FMU is extracted (default: once per test run)."""
        from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
        from fmpy.logging import addLoggerProxy

        md, extracted = _extracted(fmu)
        folder = folder or extracted
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = fmi2CallbackLoggerTYPE(lambda _env, _name, _status, _category, text:
                                                       messages.append(text.decode()))
        addLoggerProxy(byref(self.callbacks))
        self.slave = FMU2Slave(guid=md.guid, unzipDirectory=folder, modelIdentifier=md.coSimulation.modelIdentifier,
                               instanceName=name)
        self.slave.instantiate(loggingOn=False, callbacks=self.callbacks)
        self.resources = Path(folder) / "resources"

    def initialise(self, strings: dict | None = None) -> None:
        self.slave.setupExperiment(startTime=0.0)
        for name, value in (strings or {}).items():
            self.slave.setString([self.vr[name]], [value])
        self.slave.enterInitializationMode()
        self.slave.exitInitializationMode()

    def step(self, t: float) -> None:
        self.slave.doStep(t, STEP)

    def state(self):
        return self.slave.getFMUstate()

    def set(self, state) -> int:
        return _status(self.slave.setFMUstate, state)

    def serialized(self) -> bytes:
        return bytes(self.slave.serializeFMUstate(self.slave.getFMUstate()))

    def deserialize(self, data: bytes) -> int:
        return _status(self.slave.deSerializeFMUstate, data)

    def free(self) -> None:
        self.slave.freeInstance()


class Fmi3(Fmi2):
    """The same on fmpy's FMU3Slave."""

    set_function, deserialize_function = "fmi3SetFMUState", "fmi3DeserializeFMUState"

    def __init__(self, fmu: Path, name: str, messages: list, folder: str | None = None):
        from fmpy.fmi3 import FMU3Slave

        md, extracted = _extracted(fmu)
        folder = folder or extracted
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.slave = FMU3Slave(guid=md.guid, unzipDirectory=folder, modelIdentifier=md.coSimulation.modelIdentifier,
                               instanceName=name)
        self.slave.instantiate(loggingOn=False, logMessage=lambda _e, _s, _c, text: messages.append(text.decode()))
        self.resources = Path(folder) / "resources"

    def initialise(self, strings: dict | None = None) -> None:
        for name, value in (strings or {}).items():
            self.slave.setString([self.vr[name]], [value])
        self.slave.enterInitializationMode(startTime=0.0)
        self.slave.exitInitializationMode()

    def state(self):
        return self.slave.getFMUState()

    def set(self, state) -> int:
        return _status(self.slave.setFMUState, state)

    def serialized(self) -> bytes:
        return bytes(self.slave.serializeFMUState(self.slave.getFMUState()))

    def deserialize(self, data: bytes) -> int:
        return _status(self.slave.deserializeFMUState, data)


LAYERS = {"native": Fmi2, "native3": Fmi3}


@pytest.fixture(params=sorted(LAYERS))
def layer(request, native_fmu_path):
    fmu = native_fmu_path if request.param == "native" else ensure(NATIVE3_VEHICLE).path
    return LAYERS[request.param], fmu


def _flown(kind, fmu, name, messages, strings=None, folder=None):
    """An instance initialised (with the String parameters `strings`) that flew 10 steps."""
    instance = kind(fmu, name, messages, folder)
    instance.initialise(strings)
    for n in range(10):
        instance.step(n * STEP)
    return instance


def _refused(instance, state, messages) -> str:
    """The one message of a refused set: it names the function, says not restored, and why."""
    messages.clear()
    assert instance.set(state) == FMI_ERROR
    assert len(messages) == 1, messages
    (message,) = messages
    assert message.startswith(f"{instance.set_function}: {NOT_RESTORED}"), message
    return message[len(f"{instance.set_function}: {NOT_RESTORED}"):]


def _restores(target, source, messages) -> None:
    """The source's state restores into target, silently, and both fly on alike."""
    messages.clear()
    assert target.set(source.state()) == 0
    assert messages == []
    for n in range(10, 20):
        source.step(n * STEP)
        target.step(n * STEP)
    outputs = [v for k, v in source.vr.items() if k in ("Z", "u", "q", "altitude", "mach")]
    read = (lambda i: i.slave.getFloat64(outputs)) if hasattr(source.slave, "getFloat64") else \
        (lambda i: i.slave.getReal(outputs))
    assert list(read(target)) == list(read(source))


def test_a_live_state_into_a_fresh_instance_restores_on_the_tables_it_names(layer):
    kind, fmu = layer
    messages: list = []
    source, fresh = _flown(kind, fmu, "source", messages), kind(fmu, "fresh", messages)
    _restores(fresh, source, messages)
    source.free()
    fresh.free()


def test_a_state_into_an_instance_with_another_aero_database_restores_on_its_own(layer, tmp_path):
    kind, fmu = layer
    messages: list = []
    source = _flown(kind, fmu, "source", messages)
    other = tmp_path / "same_numbers.txt"
    shutil.copyfile(source.resources / "example_sphere_cone.txt", other)
    target = _flown(kind, fmu, "target", messages, {"aero_database": str(other)})
    _restores(target, source, messages)
    source.free()
    target.free()


def test_a_state_into_an_instance_with_another_atmosphere_restores_on_its_own(layer, tmp_path):
    kind, fmu = layer
    messages: list = []
    air = tmp_path / "us1976_copy.txt"
    shutil.copyfile(Path(_extracted(fmu)[1]) / "resources" / "us1976.txt", air)
    source = _flown(kind, fmu, "source", messages, {"atmosphere": str(air)})
    target = _flown(kind, fmu, "target", messages)
    _restores(target, source, messages)
    source.free()
    target.free()


def test_a_state_whose_aero_database_is_gone_names_it(layer, tmp_path):
    kind, fmu = layer
    messages: list = []
    database = tmp_path / "database.txt"
    shutil.copyfile(Path(_extracted(fmu)[1]) / "resources" / "example_sphere_cone.txt", database)
    source = _flown(kind, fmu, "source", messages, {"aero_database": str(database)})
    database.unlink()
    target = _flown(kind, fmu, "target", messages)
    assert _refused(target, source.state(), messages) == (
        f"the state needs the aero database {database}, which does not load here: cannot open: No such file or "
        "directory")
    target.step(10 * STEP)                          # unchanged: it flies on from its own state
    source.free()
    target.free()


def test_a_state_of_a_table_file_since_changed_says_so(layer, tmp_path):
    kind, fmu = layer
    messages: list = []
    database = tmp_path / "database.txt"
    shutil.copyfile(Path(_extracted(fmu)[1]) / "resources" / "example_sphere_cone.txt", database)
    source = _flown(kind, fmu, "source", messages, {"aero_database": str(database)})
    with database.open("a") as file:
        file.write("# edited after the state was taken\n")
    target = _flown(kind, fmu, "target", messages, {"aero_database": str(database)})
    assert _refused(target, source.state(), messages) == (
        f"the state was taken with the aero database {database} as it was then, and the file has changed "
        "since (its contents differ)")
    source.free()
    target.free()


def test_a_state_into_a_copy_of_the_fmu_with_other_tables_names_both(layer, tmp_path):
    """Another extraction of the FMU whose bundled database differs (by a comment): the state's
    default database, found in that copy's resources, is not the one it was taken with."""
    kind, fmu = layer
    messages: list = []
    copy = extract(str(fmu), str(tmp_path / "copy"))
    with (Path(copy) / "resources" / "example_sphere_cone.txt").open("a") as file:
        file.write("# another build's database\n")
    source = _flown(kind, fmu, "source", messages)
    target = _flown(kind, fmu, "target", messages, folder=copy)
    assert _refused(target, source.state(), messages) == (
        f"the state was taken with the aero database {source.resources / 'example_sphere_cone.txt'}, and "
        f"{target.resources / 'example_sphere_cone.txt'}, which its parameter names here, holds other contents")
    source.free()
    target.free()


def test_a_state_of_the_thrust_law_into_the_vehicle_names_its_size(native_fmu_path):
    """Both FMI 2 FMUs share the layer (its magic and version): the size tells them apart."""
    messages: list = []
    law = Fmi2(ensure(NATIVE_THRUST_LAW).path, "law", messages)
    law.initialise()
    vehicle = Fmi2(native_fmu_path, "vehicle", messages)
    vehicle.initialise()
    size = len(law.serialized())
    messages.clear()
    assert vehicle.set(law.state()) == FMI_ERROR
    assert messages == [f"fmi2SetFMUstate: not an FMU state of this FMU: its size {size} bytes is not this "
                        f"FMU's {len(vehicle.serialized())} (a state of another model, or of another build "
                        "or platform)"]
    law.free()
    vehicle.free()


def test_a_state_of_the_other_fmi_layer_names_its_magic(native_fmu_path):
    messages: list = []
    two = _flown(Fmi2, native_fmu_path, "two", messages)
    three = _flown(Fmi3, ensure(NATIVE3_VEHICLE).path, "three", messages)
    for source, target, magic, expected in ((two, three, 0x52563646, 0x52563633),
                                            (three, two, 0x52563633, 0x52563646)):
        messages.clear()
        assert target.deserialize(source.serialized()) == FMI_ERROR
        assert messages == [f"{target.deserialize_function}: not an FMU state of this FMU: its magic number "
                            f"0x{magic:08x} is not this FMI layer's 0x{expected:08x} (a state of another FMU "
                            "or of the other FMI version, or no FMU state)"]
    two.free()
    three.free()


def test_a_state_of_another_build_names_its_version(layer):
    """A serialized state kept from a build with another format version (here: its version
    field patched, which the check reads before the checksum)."""
    kind, fmu = layer
    messages: list = []
    instance = _flown(kind, fmu, "a", messages)
    data = instance.serialized()
    (version,) = struct.unpack_from("<I", data, VERSION_OFFSET)
    older = data[:VERSION_OFFSET] + struct.pack("<I", version - 1) + data[VERSION_OFFSET + 4:]
    messages.clear()
    assert instance.deserialize(older) == FMI_ERROR
    assert messages == [f"{instance.deserialize_function}: not an FMU state of this FMU: its format version "
                        f"{version - 1} is not this FMU's {version} (a state of an older or newer build)"]
    instance.free()
