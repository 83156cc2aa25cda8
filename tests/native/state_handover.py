"""Hand an FMU state of a native FMU to a new instance (run as a script, one FMU per process).

    state_handover.py FMU FOLDER fly       # extract FMU into FOLDER/a; fly it whole to the ground;
                                           # at SAVE_AT_S take its state into a new instance of this
                                           # process and fly that on; write the serialized state
                                           # to FOLDER/state.bin
    state_handover.py FMU FOLDER restore   # extract FMU into FOLDER/b (another folder, a process
                                           # with no table loaded); the state of FOLDER/state.bin
                                           # into a new instance only instantiated, and into one
                                           # initialised; fly each on

Prints one JSON object: for each flight its rows, [t, every Real output ...] at each
communication point t = n STEP_S from the one it starts at, to the last before the ground
(FMI 2: the step that returns fmi2Discard; FMI 3: terminateSimulation); and the statuses of
the calls that hand the state over. Every float is written with repr, which reads back exact.
"""

import json
import sys
from ctypes import byref
from pathlib import Path

from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException

STEP_S = 0.1
SAVE_AT_S = 15.0
SAVE_AT = round(SAVE_AT_S / STEP_S)   # the communication point index of the state
LAST = 10_000                         # communication points at most (the ground is at ~417)


def _status(function, *args) -> int:
    try:
        result = function(*args)
    except FMICallException as error:
        return error.status
    return 0 if result is None or not isinstance(result, int) else result


class Instance:
    """One instance of the FMU in `folder`, on fmpy's FMU2Slave or FMU3Slave."""

    def __init__(self, description, folder: str, name: str):
        self.three = description.fmiVersion.startswith("3")
        self.messages: list[str] = []
        outputs = [v for v in description.modelVariables if v.causality == "output"]
        self.vrs = [v.valueReference for v in outputs]
        options = dict(guid=description.guid, unzipDirectory=folder, instanceName=name,
                       modelIdentifier=description.coSimulation.modelIdentifier)
        if self.three:
            from fmpy.fmi3 import FMU3Slave

            self.slave = FMU3Slave(**options)
            self.slave.instantiate(logMessage=lambda _e, _s, _c, text: self.messages.append(text.decode()))
        else:
            from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
            from fmpy.logging import addLoggerProxy

            self.callbacks = fmi2CallbackFunctions()   # kept: the FMU calls it for its lifetime
            self.callbacks.logger = fmi2CallbackLoggerTYPE(lambda _env, _name, _status, _category, text:
                                                           self.messages.append(text.decode()))
            addLoggerProxy(byref(self.callbacks))
            self.slave = FMU2Slave(**options)
            self.slave.instantiate(callbacks=self.callbacks)

    def initialise(self) -> None:
        if self.three:
            self.slave.enterInitializationMode(startTime=0.0)
        else:
            self.slave.setupExperiment(startTime=0.0)
            self.slave.enterInitializationMode()
        self.slave.exitInitializationMode()

    def outputs(self) -> list[float]:
        get = self.slave.getFloat64 if self.three else self.slave.getReal
        return list(get(self.vrs))

    def step(self, n: int) -> bool:
        """The step from n STEP_S; False when the FMU ends the run there."""
        if self.three:
            _event, terminate, _early, _last = self.slave.doStep(n * STEP_S, STEP_S)
            return not terminate
        return _status(self.slave.doStep, n * STEP_S, STEP_S) == 0

    def fly(self, first: int, last: int = LAST) -> list:
        """Rows from communication point `first` until the ground (or `last`)."""
        rows = [[first * STEP_S, *self.outputs()]]
        for n in range(first, last):
            if not self.step(n):
                break
            rows.append([(n + 1) * STEP_S, *self.outputs()])
        return rows

    def get_state(self):
        return self.slave.getFMUState() if self.three else self.slave.getFMUstate()

    def set_state(self, state) -> int:
        return _status(self.slave.setFMUState if self.three else self.slave.setFMUstate, state)

    def serialize(self, state) -> bytes:
        return bytes((self.slave.serializeFMUState if self.three else self.slave.serializeFMUstate)(state))

    def deserialize(self, data: bytes):
        return (self.slave.deserializeFMUState if self.three else self.slave.deSerializeFMUstate)(data)

    def free(self) -> None:
        self.slave.freeInstance()


def fly(fmu: str, folder: Path) -> dict:
    description = read_model_description(fmu)
    unzipped = extract(fmu, str(folder / "a"))
    whole = Instance(description, unzipped, "whole")
    whole.initialise()
    rows = whole.fly(0)
    first = Instance(description, unzipped, "first")
    first.initialise()
    first.fly(0, SAVE_AT)
    state = first.get_state()
    (folder / "state.bin").write_bytes(first.serialize(state))
    fresh = Instance(description, unzipped, "fresh")                 # instantiated only
    handed = fresh.set_state(state)
    report = {"whole": rows, "same_process": fresh.fly(SAVE_AT) if handed == 0 else [],
              "statuses": {"same_process": handed}, "messages": first.messages + fresh.messages}
    for instance in (whole, first, fresh):
        instance.free()
    return report


def restore(fmu: str, folder: Path) -> dict:
    description = read_model_description(fmu)
    unzipped = extract(fmu, str(folder / "b"))
    data = (folder / "state.bin").read_bytes()
    report: dict = {"statuses": {}, "messages": []}
    for kind in ("instantiated", "initialised"):
        instance = Instance(description, unzipped, kind)
        if kind == "initialised":
            instance.initialise()
        status = instance.set_state(instance.deserialize(data))
        report["statuses"][kind] = status
        report[kind] = instance.fly(SAVE_AT) if status == 0 else []
        report["messages"] += instance.messages
        instance.free()
    return report


if __name__ == "__main__":
    path, work, mode = sys.argv[1], Path(sys.argv[2]), sys.argv[3]
    print(json.dumps((fly if mode == "fly" else restore)(path, work)))
