"""Make the FMI calls of docs/interop.md ("Error statuses of the pythonfmu FMU") on one FMU
through fmpy, in a fresh interpreter (run as a script), and print their statuses.

Reads {"fmu": PATH, "logging": bool, "calls": [...]} on stdin, each call one of
  {"get": [vr, ...]}                     raw fmi2GetReal into an array prefilled with -1.0
  {"set": [vr, ...], "values": [...]}    raw fmi2SetReal
  {"step": h}                            fmi2DoStep from where the last OK step ended
made after fmi2Instantiate(loggingOn=logging), fmi2SetupExperiment(0) and the
initialisation. Prints {"results": [{"status", "values"}], "messages": [[status,
category, text], ...]}. Like tests/fmu/probe.py it never imports the project's
packages, so a pythonfmu FMU runs on the physics packed in it.
"""

import json
import os
import sys
from ctypes import byref

from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2Real, fmi2ValueReference
from fmpy.logging import addLoggerProxy


def _status(function, *args) -> int:
    try:
        return function(*args)
    except FMICallException as error:
        return error.status


def main() -> None:
    program = json.load(sys.stdin)
    md = read_model_description(program["fmu"])
    messages = []
    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(lambda _env, _name, status, category, text: messages.append(
        [status, category.decode() if category else None, text.decode()]))
    addLoggerProxy(byref(callbacks))
    slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(program["fmu"]), instanceName="a",
                      modelIdentifier=md.coSimulation.modelIdentifier)
    slave.instantiate(loggingOn=program["logging"], callbacks=callbacks)
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    results, time = [], 0.0
    for call in program["calls"]:
        if "step" in call:
            status = _status(slave.fmi2DoStep, slave.component, time, call["step"], 1)
            time += call["step"] if status == 0 else 0.0
            results.append({"status": status, "values": []})
            continue
        references = call["get"] if "get" in call else call["set"]
        vrs = (fmi2ValueReference * len(references))(*references)
        if "set" in call:
            values = (fmi2Real * len(vrs))(*call["values"])
            status = _status(slave.fmi2SetReal, slave.component, vrs, len(vrs), values)
        else:
            values = (fmi2Real * len(vrs))(*[-1.0] * len(vrs))
            status = _status(slave.fmi2GetReal, slave.component, vrs, len(vrs), values)
        results.append({"status": status, "values": list(values)})
    json.dump({"results": results, "messages": messages}, sys.stdout)


if __name__ == "__main__":
    main()
    sys.stdout.flush()
    os._exit(0)   # as tests/fmu/probe.py: pythonfmu's library can abort in its exit-time destructors
