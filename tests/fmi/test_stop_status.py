"""A run that ends inside the FMU ends the host's run, not the host (FMI 2.0.5 4.2.3, FMI 3.0 4.2.1).

The vehicle reaches the ground at 41.7 s on its default experiment. The FMI 2 FMUs discard that
step and then say fmi2Terminated = true and fmi2LastSuccessfulTime = the step's start (the time of
their outputs); the FMI 3 twin returns fmi3OK with terminateSimulation. fmpy's simulate_fmu, which
asks for these, returns the trajectory to the ground for every FMU, the pythonfmu one included.
Before the fix the native FMUs answered fmi2Error ("not supported") and fmpy raised.
"""

import fmpy
import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave, fmi2Discard, fmi2DoStepStatus, fmi2LastSuccessfulTime, fmi2OK, fmi2Terminated
from fmpy.fmi3 import FMU3Slave

from orchestrator.builds.products import NATIVE3_VEHICLE, NATIVE_THRUST_LAW, ensure
from tests.conftest import simulated_in_fresh_interpreter

GROUND_S = 41.7
"""The last communication point (0.1 s grid) before the default entry reaches the ground."""


def test_fmpy_flies_each_fmu_to_the_ground_and_keeps_the_trajectory(fmu_path, native_fmu_path):
    python, native, native3 = (simulated_in_fresh_interpreter(p, stop_time=400.0, output_interval=0.1,
                                                              output=["Z", "u", "q"])
                               for p in (fmu_path, native_fmu_path, ensure(NATIVE3_VEHICLE).path))
    assert python["time"][-1] == pytest.approx(GROUND_S, abs=1e-9)
    assert native["time"][-1] == pytest.approx(GROUND_S, abs=1e-9)      # fmi2LastSuccessfulTime
    assert len(native["time"]) == len(python["time"]) == len(native3["time"]) == 419
    for name in ("Z", "u", "q"):       # the same rows, bit for bit, the last (the ground's step start) included
        assert np.array_equal(native[name], python[name])
        assert np.array_equal(native3[name], native[name])
    assert -native["Z"][-1] > 0.0      # the outputs are those of the last good state, above the ground


def _instantiated(slave_class, path, tmp_path):
    """An FMU2Slave or FMU3Slave of the FMU at `path` (extracted into tmp_path), instantiated; its
    model description."""
    description = read_model_description(str(path))
    slave = slave_class(guid=description.guid, unzipDirectory=extract(str(path), str(tmp_path)),
                        modelIdentifier=description.coSimulation.modelIdentifier, instanceName="probe")
    slave.instantiate()
    return slave, description


def _fmi2_slave(path, tmp_path, inputs=None):
    """An initialised FMU2Slave, its Real `inputs` ({name: value}) set."""
    slave, description = _instantiated(FMU2Slave, path, tmp_path)
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    vr = {v.name: v.valueReference for v in description.modelVariables}
    for name, value in (inputs or {}).items():
        slave.setReal([vr[name]], [value])
    slave.exitInitializationMode()
    return slave


def _raw(slave, name, value_type):
    function = getattr(slave.dll, name)
    function.restype = fmpy.fmi2.fmi2Status
    function.argtypes = [fmpy.fmi2.fmi2Component, fmpy.fmi2.fmi2StatusKind, fmpy.fmi2.POINTER(value_type)]
    return lambda kind: _call(function, slave.component, kind, value_type)


def _call(function, component, kind, value_type):
    value = value_type()
    status = function(component, kind, fmpy.fmi2.byref(value))
    return status, value.value


def _step_to_discard(slave, step=0.1, limit=10_000):
    """Steps of `step` until one is discarded: its start (s)."""
    function = slave.dll.fmi2DoStep
    for n in range(limit):
        if function(slave.component, n * step, step, 1) == fmi2Discard:
            return n * step
    raise AssertionError("never discarded")


@pytest.mark.parametrize("which", ["vehicle", "thrust_law"])
def test_fmi2_status_after_a_discarded_step(which, native_fmu_path, tmp_path):
    """fmi2Terminated false while the steps go on, true after the discard; fmi2LastSuccessfulTime the
    discarded step's start; the asynchronous statuses fmi2Discard ("cannot be retrieved"), not Error.
    The thrust law is given mass 0, which it refuses at its first step."""
    slave = _fmi2_slave(native_fmu_path if which == "vehicle" else ensure(NATIVE_THRUST_LAW).path, tmp_path,
                        {} if which == "vehicle" else {"mass": 0.0})
    boolean = _raw(slave, "fmi2GetBooleanStatus", fmpy.fmi2.fmi2Boolean)
    real = _raw(slave, "fmi2GetRealStatus", fmpy.fmi2.fmi2Real)
    integer = _raw(slave, "fmi2GetStatus", fmpy.fmi2.fmi2Status)
    assert boolean(fmi2Terminated) == (fmi2OK, 0)
    assert real(fmi2LastSuccessfulTime) == (fmi2OK, 0.0)
    stopped_at = _step_to_discard(slave)
    if which == "vehicle":
        assert stopped_at == pytest.approx(GROUND_S, abs=1e-9)
    else:
        assert stopped_at == 0.0
    assert boolean(fmi2Terminated) == (fmi2OK, 1)
    assert real(fmi2LastSuccessfulTime) == (fmi2OK, stopped_at)
    assert integer(fmi2DoStepStatus)[0] == fmi2Discard
    slave.terminate()
    slave.freeInstance()


def test_fmi3_stop_is_ok_with_terminate_simulation(tmp_path):
    slave, _ = _instantiated(FMU3Slave, ensure(NATIVE3_VEHICLE).path, tmp_path)
    slave.enterInitializationMode(startTime=0.0)
    slave.exitInitializationMode()
    step, t = 0.1, 0.0
    for n in range(10_000):
        t = n * step
        _event, terminate, early, last = slave.doStep(currentCommunicationPoint=t, communicationStepSize=step)
        if terminate:
            break
    assert t == pytest.approx(GROUND_S, abs=1e-9)
    assert (early, last) == (False, t)      # the outputs are those of the step's start
    slave.terminate()
    slave.freeInstance()
