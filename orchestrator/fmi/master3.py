"""The fmpy master's instance of an FMI 3.0 co-simulation FMU (build/RV6DOF_native3.fmu, `fmu: native3`).

The same life cycle as the FMI 2 instance (orchestrator.fmi.master.FmuInstance:
instantiate once, reset per run, one read per step through the FMU's own C
functions); only the FMI calls differ: fmi3InstantiateCoSimulation with a
per-instance log callback, fmi3EnterInitializationMode with the start time,
fmi3DoStep with its four output arguments, fmi3GetFloat64.
"""

from ctypes import byref

from fmpy.fmi3 import FMU3Slave, fmi3Boolean, fmi3Float64

from .master import FMI_DISCARD, FMI_OK, STATUS_NAMES, FmuInstance


class Fmu3Instance(FmuInstance):
    """One FMU3Slave, instantiated once and reset for every run; flown by the master's
    Python loop over the FMI 3 calls (the compiled loop speaks FMI 2 only)."""

    def _instantiate(self):
        slave = FMU3Slave(guid=self.session.guid, unzipDirectory=self.session.unzipped,
                          modelIdentifier=self.session.model_identifier, instanceName=self.name)
        slave.instantiate(loggingOn=True, logMessage=self._on_log)
        return slave

    run = FmuInstance.run_own_loop

    def _on_log(self, _environment, status, _category, message) -> None:
        self.log.append((STATUS_NAMES[status], message.decode(errors="replace")))

    def _enter_initialisation(self, typed: dict[str, dict]) -> int:
        slave = self._slave
        for vr, value in typed["Boolean"].items():
            slave.setBoolean([vr], [value])
        for vr, value in typed["String"].items():
            slave.setString([vr], [value])
        if typed["Real"]:
            slave.setFloat64(list(typed["Real"]), list(typed["Real"].values()))
        slave.enterInitializationMode(startTime=0.0)
        return self._call(slave.fmi3ExitInitializationMode, slave.component)

    def _loop_functions(self, vr_array, values):
        component, width = self._slave.component, len(values)
        do_step, get_float64 = self._raw("fmi3DoStep"), self._raw("fmi3GetFloat64")
        event, terminate, early, reached = fmi3Boolean(), fmi3Boolean(), fmi3Boolean(), fmi3Float64()
        outputs = (byref(event), byref(terminate), byref(early), byref(reached))

        def step(t: float, h: float) -> int:
            status = do_step(component, t, h, True, *outputs)
            # a model that stops returns fmi3OK with terminateSimulation, its outputs those of the
            # step's start: the end of the run, as FMI 2's fmi2Discard
            return FMI_DISCARD if status == FMI_OK and terminate.value else status

        return step, (lambda: get_float64(component, vr_array, width, values, width))
