"""The fmpy co-simulation master: one extracted FMU, instances kept for the whole run.

One session for FMI 2.0 and FMI 3.0 FMUs: FmuSession reads the FMU's version and
makes its instances FmuInstance (FMI 2) or Fmu3Instance (FMI 3: the same life
cycle, only the FMI calls differ: fmi3InstantiateCoSimulation with a
per-instance log callback, fmi3EnterInitializationMode with the start time,
fmi3DoStep with its four output arguments, fmi3GetFloat64).

Per run of an instance: reset (which restores every default), set every
parameter again, initialise, then doStep on the communication grid
t_n = n * step with one getReal per step. Variables are looked up by name in
the model description. FMU log messages are kept per instance so a rejected
candidate can say why.
"""

import shutil
from ctypes import byref
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave, fmi2Real, fmi2ValueReference
from fmpy.fmi3 import FMU3Slave, fmi3Boolean, fmi3Float64

from rv6dof.frames import STATE_NAMES

from ..errors import RunError
from ..io.native_tables import convert_aero_database, convert_atmosphere_table
from ..paths import NATIVE3_FMU, NATIVE_FMU
from .fmi2_log import LogRoute
from .pythonfmu_exit import release_interpreter_guard
from .stepping import CHUNK_ROWS, FlightPlan, Record, Start, fly

NATIVE_MODEL_IDENTIFIER = NATIVE_FMU.stem
NATIVE_MODEL_IDENTIFIERS = (NATIVE_MODEL_IDENTIFIER, NATIVE3_FMU.stem)
"""The native vehicles (FMI 2 and FMI 3): they read aero databases as converted text."""
_CONVERTED = {"aero_database": (".json", convert_aero_database), "atmosphere": (".csv", convert_atmosphere_table)}
"""String parameters whose files the native FMU reads converted: (suffix converted, converter)."""

FMI_OK, FMI_WARNING, FMI_DISCARD = 0, 1, 2
_CHUNK_ROWS = CHUNK_ROWS
STATUS_NAMES = ("ok", "warning", "discard", "error", "fatal", "pending")

@dataclass(frozen=True)
class Trajectory:
    """Outputs on the communication grid: times (n,), values (n, len(names))."""

    names: tuple[str, ...]
    times: np.ndarray
    values: np.ndarray

    def channel(self, name: str) -> np.ndarray:
        return self.values[:, self.names.index(name)]

    @property
    def states(self) -> np.ndarray:
        """The 11 state channels in rv6dof.frames.STATE_NAMES order."""
        return self.values[:, [self.names.index(n) for n in STATE_NAMES]]


@dataclass
class RunOutcome:
    """What one run of an instance produced: the grid points reached and why it stopped."""

    trajectory: Trajectory
    ok: bool
    message: str = ""
    log: list = field(default_factory=list)


class FmuInstance:
    """One FMU2Slave, instantiated once and reset for every run."""

    def __init__(self, session: "FmuSession", name: str):
        self.session = session
        self.name = name
        self.log: list[tuple[str, str]] = []
        self._slave = self._instantiate()
        self._fresh = True
        self._plans: dict[tuple[str, ...], FlightPlan] = {}
        self._start: Start | None = None
        self._kinds: dict[tuple[str, ...], list[tuple[str, str, int]] | str] = {}

    def _instantiate(self):
        slave = FMU2Slave(guid=self.session.guid, unzipDirectory=self.session.unzipped,
                          modelIdentifier=self.session.model_identifier, instanceName=self.name)
        slave.instantiate(loggingOn=True, callbacks=self.session.callbacks)
        release_interpreter_guard(slave.dll)   # a pythonfmu FMU: nothing for the exit to free twice
        return slave

    def _call(self, function, *args) -> int:
        try:
            return function(*args)
        except FMICallException as error:
            return error.status

    def initialise(self, parameters: dict) -> str | None:
        """Reset (unless fresh), set every parameter, initialise; an error text or None."""
        self.log.clear()
        if not self._fresh:
            self._slave.reset()
        self._fresh = False
        typed = self.typed_parameters(parameters)
        if isinstance(typed, str):
            return typed
        status = self._enter_initialisation(typed)
        if status > FMI_WARNING:
            return self.log_text() or f"exitInitializationMode returned {STATUS_NAMES[status]}"
        return None

    def typed_parameters(self, parameters: dict) -> dict[str, dict] | str:
        """{Real|Boolean|String: {value reference: value}} of `parameters`, or what is wrong."""
        names = tuple(parameters)
        kinds = self._kinds.get(names)
        if kinds is None:
            kinds = self._kinds[names] = self._parameter_kinds(names)
        if isinstance(kinds, str):
            return kinds
        typed: dict[str, dict] = {"Real": {}, "Boolean": {}, "String": {}}
        for (name, kind, vr), value in zip(kinds, parameters.values(), strict=True):
            if kind == "Real":
                typed[kind][vr] = float(value)
            elif kind == "Boolean":
                typed[kind][vr] = bool(value)
            elif kind == "String":
                try:
                    typed[kind][vr] = self.session.string_value(name, str(value))
                except (OSError, ValueError) as error:
                    return f"{self.name}: parameter {name} = {str(value)!r}: {error}"
        return typed

    def _parameter_kinds(self, names: tuple[str, ...]) -> list[tuple[str, str, int]] | str:
        """(name, Real|Boolean|String|other type, value reference) of each name, or what is wrong."""
        variables = self.session.variables
        kinds = []
        for name in names:
            variable = variables.get(name)
            if variable is None:
                return f"the FMU has no variable {name!r}"
            kinds.append((name, "Real" if variable.type in ("Real", "Float64") else variable.type,
                          variable.valueReference))
        return kinds

    def _enter_initialisation(self, typed: dict[str, dict]) -> int:
        """Set the parameters ({Real|Boolean|String: {vr: value}}) and initialise: the exit status."""
        slave = self._slave
        slave.setupExperiment(startTime=0.0)
        for vr, value in typed["Boolean"].items():
            slave.setBoolean([vr], [value])
        for vr, value in typed["String"].items():
            slave.setString([vr], [value])
        slave.setReal(list(typed["Real"]), list(typed["Real"].values()))
        slave.enterInitializationMode()
        return self._call(slave.fmi2ExitInitializationMode, slave.component)

    def _loop_functions(self, vr_array, values):
        """(do_step(t, h) -> status, read() into `values`): the FMU's own C functions, no wrapper."""
        component, width = self._slave.component, len(values)
        do_step, get_real = self._raw("fmi2DoStep"), self._raw("fmi2GetReal")
        return (lambda t, h: do_step(component, t, h, 1)), (lambda: get_real(component, vr_array, width, values))

    def log_text(self) -> str:
        return "; ".join(message for level, message in self.log if level in ("error", "fatal", "discard"))

    def run(self, parameters: dict, names: tuple[str, ...], step: float, *, n_steps: int | None = None,
            stop_below: float | None = None, max_steps: int = 10**7) -> RunOutcome:
        """Fly n_steps, or until `altitude` <= stop_below (m); one getReal per step.

        The flight is a stepping plan (orchestrator/fmi/stepping.py): one output
        port, one record, the stop rule "altitude at or below stop_below",
        flown by the compiled loop (the FMU's own fmi2DoStep and fmi2GetReal,
        no Python per step) or its Python twin; every status is checked. The
        instance's start (reset, parameters, initialisation: stepping.Start) is
        part of the same flight, so a run is one call into C.
        """
        self.log.clear()
        names = tuple(names)
        limit = n_steps if n_steps is not None else max_steps
        typed = self.typed_parameters(parameters)
        if isinstance(typed, str):
            empty = Trajectory(names, np.zeros(0), np.zeros((0, len(names))))
            return RunOutcome(empty, False, typed, list(self.log))
        plan = self._plans.get(names)
        if plan is None:
            plan = self._plans[names] = FlightPlan()
            plan.port(self, names)
            plan.pre, plan.after, plan.records = [0], [0], [Record(0, len(names))]
        altitude = names.index("altitude") if stop_below is not None else -1
        plan.stop = (0, altitude, float(stop_below)) if stop_below is not None else None
        if self._start is None:
            self._start = Start(self)
        plan.starts = [(0, self._start.prepare(typed, fresh=self._fresh))]
        self._fresh = False
        flown = fly(plan, step, limit)
        values = flown.rows[0]
        base = values.base
        if not (isinstance(base, np.ndarray) and base.shape == values.shape):   # not every row preallocated used
            base = values.copy()
        trajectory = Trajectory(names, np.arange(len(values)) * step, base)
        message = "" if flown.ok else flown.problem(plan, STATUS_NAMES)
        return RunOutcome(trajectory, flown.ok, message, list(self.log))

    def run_own_loop(self, parameters: dict, names: tuple[str, ...], step: float, *,
                     n_steps: int | None = None, stop_below: float | None = None,
                     max_steps: int = 10**7) -> RunOutcome:
        """`run` with a Python loop over `_loop_functions` (the FMU's own C functions, no
        wrapper): for FMUs the compiled loop does not speak (FMI 3, Fmu3Instance)."""
        problem = self.initialise(parameters)
        width = len(names)
        vr_array = (fmi2ValueReference * width)(*[self.session.variables[n].valueReference for n in names])
        values = (fmi2Real * width)()
        latest = np.frombuffer(values, dtype=np.float64)  # a view of `values`, no copy
        do_step, read = self._loop_functions(vr_array, values)
        limit = n_steps if n_steps is not None else max_steps
        rows = np.empty((min(limit, _CHUNK_ROWS) + 1, width))
        count = 0
        if problem is None:
            read()
            rows[0] = latest
            count = 1
        altitude = names.index("altitude") if stop_below is not None else -1
        n = 0
        while problem is None and n < limit:
            status = do_step(n * step, step)
            if status > FMI_WARNING:
                problem = (self.log_text() or f"doStep returned {STATUS_NAMES[status]}") + \
                    f" (at t = {n * step:.4g} s)"
                break
            n += 1
            read()
            if count == len(rows):
                rows = np.concatenate([rows, np.empty_like(rows)])
            rows[count] = latest
            count += 1
            if altitude >= 0 and values[altitude] <= stop_below:
                break
        times = np.arange(count) * step
        trajectory = Trajectory(tuple(names), times, rows[:count].copy())
        return RunOutcome(trajectory, problem is None, problem or "", list(self.log))

    @property
    def component(self):
        """The FMU's fmi2Component (the instance's handle in the FMU's own calls)."""
        return self._slave.component

    def raw(self, name: str):
        """The FMU's own C function `name` (ctypes, returns the fmi2Status as an int)."""
        return self._slave._functions[name]

    _raw = raw

    def close(self) -> None:
        try:
            self._slave.terminate()
        except FMICallException:
            pass
        self._slave.freeInstance()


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


class FmuSession:
    """An FMU extracted once, with named instances kept for the whole run."""

    def __init__(self, fmu_path, instance_names=("target", "candidate")):
        try:
            description = read_model_description(str(fmu_path))
        except Exception as error:  # fmpy raises several types for a bad archive
            raise RunError(f"{fmu_path}: not a readable FMU ({error})") from None
        self.fmu_path = fmu_path
        self.guid = description.guid
        self.model_identifier = description.coSimulation.modelIdentifier
        self.variables = {v.name: v for v in description.modelVariables}
        self.outputs = tuple(v.name for v in description.modelVariables if v.causality == "output")
        self.unzipped = extract(str(fmu_path))
        self.native = self.model_identifier in NATIVE_MODEL_IDENTIFIERS
        self._converted: dict[str, str] = {}
        self._logs: dict[str, FmuInstance] = {}
        # FMI 2 messages come through the master's own proxy (orchestrator/fmi/fmi2_log.py),
        # not fmpy's process-wide one, which any other fmpy caller rebinds
        self._log_route = LogRoute(self.on_log)
        self.callbacks = self._log_route.callbacks
        kind = Fmu3Instance if description.fmiVersion.startswith("3") else FmuInstance
        self.instances = {name: kind(self, name) for name in instance_names}
        self._logs.update(self.instances)

    def string_value(self, name: str, value: str) -> str:
        """The value to set for a String parameter: the native FMU reads aero databases
        and atmosphere tables as converted text (docs/native_fmu.md), so a JSON
        database or a CSV atmosphere is converted once per session into the
        extracted FMU's folder."""
        suffix, convert = _CONVERTED.get(name, ("", None))
        if not (self.native and convert is not None and value.lower().endswith(suffix)):
            return value
        if value not in self._converted:
            target = Path(self.unzipped) / "converted" / f"{len(self._converted)}-{Path(value).stem}.txt"
            target.parent.mkdir(exist_ok=True)
            convert(Path(value), target)  # OSError, AeroDatabaseError, AtmosphereTableError
            self._converted[value] = str(target)
        return self._converted[value]

    def on_log(self, instance: bytes, status: int, _category: bytes | None, message: bytes) -> None:
        owner = self._logs.get(instance.decode(errors="replace"))
        if owner is not None:
            owner.log.append((STATUS_NAMES[status], message.decode(errors="replace")))

    def close(self) -> None:
        for instance in self.instances.values():
            instance.close()
        self.instances.clear()
        self._log_route.close()
        shutil.rmtree(self.unzipped, ignore_errors=True)

    def __enter__(self):
        return self

    def __exit__(self, *_exc):
        self.close()
