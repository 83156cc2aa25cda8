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
from pathlib import Path

import pytest
from fmpy import extract, read_model_description

from orchestrator.builds.products import NATIVE3_VEHICLE, NATIVE_THRUST_LAW, ensure
from orchestrator.fmi.fmi2_log import LogRoute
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
    slave_calls = {"get": "getFMUstate", "set": "setFMUstate", "serialize": "serializeFMUstate",
                   "deserialize": "deSerializeFMUstate"}

    def __init__(self, fmu: Path, name: str, messages: list, folder: str | None = None):
        """folder: where the FMU is extracted (default: once per test run)."""
        md, extracted = _extracted(fmu)
        folder = folder or extracted
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.slave = self._instantiated(md, folder, name, messages)
        self.resources = Path(folder) / "resources"
        self._get, self._set, self._serialize, self._deserialize = (
            getattr(self.slave, self.slave_calls[call]) for call in ("get", "set", "serialize", "deserialize"))

    def _instantiated(self, md, folder: str, name: str, messages: list):
        """The messages come through the master's own log proxy (LogRoute), kept with the instance:
        fmpy's addLoggerProxy would leave its process-wide logger, which fmpy's default callbacks
        call too, pointing at this one once it is freed (tests/fmi/test_fmi2_log.py)."""
        from fmpy.fmi2 import FMU2Slave

        self.log_route = LogRoute(lambda _name, _status, _category, text: messages.append(text.decode()))
        slave = FMU2Slave(guid=md.guid, unzipDirectory=folder, modelIdentifier=md.coSimulation.modelIdentifier,
                          instanceName=name)
        slave.instantiate(loggingOn=False, callbacks=self.log_route.callbacks)
        return slave

    def initialise(self, strings: dict | None = None) -> None:
        self.slave.setupExperiment(startTime=0.0)
        for name, value in (strings or {}).items():
            self.slave.setString([self.vr[name]], [value])
        self.slave.enterInitializationMode()
        self.slave.exitInitializationMode()

    def step(self, t: float) -> None:
        self.slave.doStep(t, STEP)

    def state(self):
        return self._get()

    def set(self, state) -> int:
        return _status(self._set, state)

    def serialized(self) -> bytes:
        return bytes(self._serialize(self._get()))

    def deserialize(self, data: bytes) -> int:
        return _status(self._deserialize, data)

    def free(self) -> None:
        self.slave.freeInstance()


class Fmi3(Fmi2):
    """The same on fmpy's FMU3Slave."""

    set_function, deserialize_function = "fmi3SetFMUState", "fmi3DeserializeFMUState"
    slave_calls = {"get": "getFMUState", "set": "setFMUState", "serialize": "serializeFMUState",
                   "deserialize": "deserializeFMUState"}

    def _instantiated(self, md, folder: str, name: str, messages: list):
        from fmpy.fmi3 import FMU3Slave

        slave = FMU3Slave(guid=md.guid, unzipDirectory=folder, modelIdentifier=md.coSimulation.modelIdentifier,
                          instanceName=name)
        slave.instantiate(loggingOn=False, logMessage=lambda _e, _s, _c, text: messages.append(text.decode()))
        return slave

    def initialise(self, strings: dict | None = None) -> None:
        for name, value in (strings or {}).items():
            self.slave.setString([self.vr[name]], [value])
        self.slave.enterInitializationMode(startTime=0.0)
        self.slave.exitInitializationMode()


LAYERS = {"native": Fmi2, "native3": Fmi3}


@pytest.fixture(params=sorted(LAYERS))
def layer(request, native_fmu_path):
    fmu = native_fmu_path if request.param == "native" else ensure(NATIVE3_VEHICLE).path
    return LAYERS[request.param], fmu


def _flown(instance, strings=None):
    """The instance initialised (with the String parameters `strings`), after 10 steps."""
    instance.initialise(strings)
    for n in range(10):
        instance.step(n * STEP)
    return instance


class Instances:
    """A test's instances of one FMU on one layer, all logging into `messages`."""

    def __init__(self, kind, fmu: Path):
        self.kind, self.fmu, self.messages, self._made = kind, fmu, [], []

    def fresh(self, name: str, folder: str | None = None):
        instance = self.kind(self.fmu, name, self.messages, folder)
        self._made.append(instance)
        return instance

    def flown(self, name: str, strings: dict | None = None, folder: str | None = None):
        return _flown(self.fresh(name, folder), strings)

    def bundled_copy(self, table: str, path: Path) -> Path:
        """`path`: a copy of the FMU's bundled `table` (resources/)."""
        shutil.copyfile(Path(_extracted(self.fmu)[1]) / "resources" / table, path)
        return path

    def free(self) -> None:
        for instance in self._made:
            instance.free()


@pytest.fixture
def made(layer):
    """The test's Instances on the layer's FMU, freed after the test."""
    instances = Instances(*layer)
    yield instances
    instances.free()


def _only_message(refusal, messages) -> str:
    """The one message logged by `refusal()` (a set or deserialize of a state), which must fail."""
    messages.clear()
    assert refusal() == FMI_ERROR
    assert len(messages) == 1, messages
    return messages[0]


def _refused(instance, state, messages) -> str:
    """The one message of a refused set: it names the function, says not restored, and why."""
    message = _only_message(lambda: instance.set(state), messages)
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


def test_a_live_state_into_a_fresh_instance_restores_on_the_tables_it_names(made):
    source = made.flown("source")
    _restores(made.fresh("fresh"), source, made.messages)


@pytest.mark.parametrize("parameter, table, side", [("aero_database", "example_sphere_cone.txt", "target"),
                                                    ("atmosphere", "us1976.txt", "source")])
def test_a_state_into_an_instance_with_other_tables_restores_on_its_own(made, tmp_path, parameter, table, side):
    """One of the two instances names a copy of a bundled table (the same numbers in another file)."""
    other = {parameter: str(made.bundled_copy(table, tmp_path / f"copy_of_{table}"))}
    source = made.flown("source", other if side == "source" else None)
    target = made.flown("target", other if side == "target" else None)
    _restores(target, source, made.messages)


def test_a_state_whose_aero_database_is_gone_names_it(made, tmp_path):
    database = made.bundled_copy("example_sphere_cone.txt", tmp_path / "database.txt")
    source = made.flown("source", {"aero_database": str(database)})
    database.unlink()
    target = made.flown("target")
    assert _refused(target, source.state(), made.messages) == (
        f"the state needs the aero database {database}, which does not load here: cannot open: No such file or "
        "directory")
    target.step(10 * STEP)                          # unchanged: it flies on from its own state


def test_a_state_of_a_table_file_since_changed_says_so(made, tmp_path):
    database = made.bundled_copy("example_sphere_cone.txt", tmp_path / "database.txt")
    source = made.flown("source", {"aero_database": str(database)})
    with database.open("a") as file:
        file.write("# edited after the state was taken\n")
    target = made.flown("target", {"aero_database": str(database)})
    assert _refused(target, source.state(), made.messages) == (
        f"the state was taken with the aero database {database} as it was then, and the file has changed "
        "since (its contents differ)")


def test_a_state_into_a_copy_of_the_fmu_with_other_tables_names_both(made, tmp_path):
    """Another extraction of the FMU whose bundled database differs (by a comment): the state's
    default database, found in that copy's resources, is not the one it was taken with."""
    copy = extract(str(made.fmu), str(tmp_path / "copy"))
    with (Path(copy) / "resources" / "example_sphere_cone.txt").open("a") as file:
        file.write("# another build's database\n")
    source = made.flown("source")
    target = made.flown("target", folder=copy)
    assert _refused(target, source.state(), made.messages) == (
        f"the state was taken with the aero database {source.resources / 'example_sphere_cone.txt'}, and "
        f"{target.resources / 'example_sphere_cone.txt'}, which its parameter names here, holds other contents")


def test_a_state_of_the_thrust_law_into_the_vehicle_names_its_size(native_fmu_path):
    """Both FMI 2 FMUs share the layer (its magic and version): the size tells them apart."""
    messages: list = []
    law = Fmi2(ensure(NATIVE_THRUST_LAW).path, "law", messages)
    law.initialise()
    vehicle = Fmi2(native_fmu_path, "vehicle", messages)
    vehicle.initialise()
    size = len(law.serialized())
    assert _only_message(lambda: vehicle.set(law.state()), messages) == (
        f"fmi2SetFMUstate: not an FMU state of this FMU: its size {size} bytes is not this FMU's "
        f"{len(vehicle.serialized())} (a state of another model, or of another build or platform)")
    law.free()
    vehicle.free()


def test_a_state_of_the_other_fmi_layer_names_its_magic(native_fmu_path):
    messages: list = []
    two = _flown(Fmi2(native_fmu_path, "two", messages))
    three = _flown(Fmi3(ensure(NATIVE3_VEHICLE).path, "three", messages))
    for source, target, magic, expected in ((two, three, 0x52563646, 0x52563633),
                                            (three, two, 0x52563633, 0x52563646)):
        refusal = lambda: target.deserialize(source.serialized())  # noqa: B023, E731  (called in this iteration)
        assert _only_message(refusal, messages) == (
            f"{target.deserialize_function}: not an FMU state of this FMU: its magic number 0x{magic:08x} is "
            f"not this FMI layer's 0x{expected:08x} (a state of another FMU or of the other FMI version, or no "
            "FMU state)")
    two.free()
    three.free()


def test_a_state_of_another_build_names_its_version(made):
    """A serialized state kept from a build with another format version (here: its version
    field patched, which the check reads before the checksum)."""
    instance = made.flown("a")
    data = instance.serialized()
    (version,) = struct.unpack_from("<I", data, VERSION_OFFSET)
    older = data[:VERSION_OFFSET] + struct.pack("<I", version - 1) + data[VERSION_OFFSET + 4:]
    assert _only_message(lambda: instance.deserialize(older), made.messages) == (
        f"{instance.deserialize_function}: not an FMU state of this FMU: its format version {version - 1} is "
        f"not this FMU's {version} (a state of an older or newer build)")
