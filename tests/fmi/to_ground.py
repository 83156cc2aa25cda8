"""Fly one FMU on its defaults past the ground in one host, in a fresh interpreter (run as a script).

    to_ground.py HOST FMU      HOST: fmpy, fmpy-ns, ecos-api or libcosim

Steps of STEP_S from t = 0 to STOP_S at most, the default entry reaching the ground at
41.71 s. libcosim's times are integer nanoseconds: fmpy-ns makes its calls (t_n = n ns / 1e9,
the step to t_(n+1), as tests/fmi/drive.py's "nanoseconds" grid). Prints one JSON object:
  {"end_s": the host's time when it stopped stepping, "failed_at": the step the host reported
   failed (its number n, from n STEP_S) or null, "error": the host's message, "states": the 11
   states read then, "largest": the largest |value| of each state over the flight}
fmpy stops at the step that returns fmi2Discard when fmi2Terminated says so (as its
simulate_fmu). Like tests/fmi/drive.py this process never imports the project's packages.
"""

import json
import sys

STATES = ("X", "Y", "Z", "psi", "theta", "u", "v", "w", "p_bar", "q", "r")
STEP_S = 0.01
STOP_S = 50.0
STEPS = round(STOP_S / STEP_S)


def _largest(largest, values):
    return [max(a, abs(b)) for a, b in zip(largest, values, strict=True)]


def _points(grid: str) -> list[tuple[float, float]]:
    if grid == "uniform":
        return [(n * STEP_S, STEP_S) for n in range(STEPS)]
    ns = round(STEP_S * 1e9)
    return [((n * ns) / 1e9, ((n + 1) * ns) / 1e9 - (n * ns) / 1e9) for n in range(STEPS)]


def _fmpy(fmu, grid="uniform"):
    from ctypes import byref

    from fmpy import extract, read_model_description
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi2 import FMU2Slave, fmi2Boolean, fmi2Terminated

    md = read_model_description(fmu)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(fmu), instanceName="v",
                      modelIdentifier=md.coSimulation.modelIdentifier)
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    states = slave.getReal([vr[s] for s in STATES])
    largest = _largest([0.0] * len(STATES), states)
    failed, error, end = None, "", STEPS * STEP_S
    for n, (t, h) in enumerate(_points(grid)):
        try:
            slave.doStep(t, h)
        except FMICallException as exception:
            terminated = fmi2Boolean()
            slave.fmi2GetBooleanStatus(slave.component, fmi2Terminated, byref(terminated))
            failed, error, end = n, f"{exception} (fmi2Terminated {bool(terminated.value)})", t
            break
        states = slave.getReal([vr[s] for s in STATES])
        largest = _largest(largest, states)
    slave.terminate()
    slave.freeInstance()
    return end, failed, error, states, largest


def _ecos(fmu):
    from ecospy import EcosSimulation, EcosSimulationStructure
    from ecospy.lib import EcosLib

    EcosLib.set_log_level("off")
    structure = EcosSimulationStructure()
    structure.add_model("v", fmu)
    simulation = EcosSimulation(step_size=STEP_S, structure=structure)
    if not simulation.init(0.0, None):
        raise RuntimeError(f"ecos init: {EcosLib.get_last_error()}")

    def read():
        return [simulation.get_real(f"v::{s}") for s in STATES]

    largest = _largest([0.0] * len(STATES), read())
    failed, error = None, ""
    for n in range(STEPS):
        if simulation.step(1) is False:
            failed, error = n, str(EcosLib.get_last_error())
            break
        largest = _largest(largest, read())
    end, states = simulation.get_time(), read()
    simulation.terminate()
    simulation.free()
    return end, failed, error, states, largest


def _libcosim(fmu):
    from libcosimpy._internal import get_last_error_message
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.FATAL)
    step_ns = round(STEP_S * 1e9)
    execution = CosimExecution.from_step_size(step_size=step_ns)
    index = execution.add_local_slave(CosimLocalSlave(fmu_path=fmu, instance_name="v"))
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    references = {v.name.decode(): v.reference for v in execution.slave_variables(index)}
    refs = [references[s] for s in STATES]
    largest = [0.0] * len(STATES)
    failed, error = None, ""
    for n in range(STEPS):              # its first step initialises, then steps from 0
        if not execution.step(1):
            failed, error = n, get_last_error_message()
            break
        largest = _largest(largest, observer.last_real_values(index, refs))
    return (execution.status().current_time / 1e9, failed, error, observer.last_real_values(index, refs),
            largest)


HOSTS = {"fmpy": _fmpy, "fmpy-ns": lambda fmu: _fmpy(fmu, "nanoseconds"), "ecos-api": _ecos, "libcosim": _libcosim}

if __name__ == "__main__":
    host, path = sys.argv[1], sys.argv[2]
    end_s, failed_at, message, final, biggest = HOSTS[host](path)
    print(json.dumps({"end_s": end_s, "failed_at": failed_at, "error": message, "states": list(final),
                      "largest": biggest}))
