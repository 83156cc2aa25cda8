"""One flight of live FMU instances as data (a FlightPlan), flown in C or in Python.

The master (orchestrator/fmi/master.py: one instance; orchestrator/fmi/system.py:
connected instances) describes a flight as ports (sets of Real variables read or
written with one fmi2GetReal / fmi2SetReal), the connections' moves, the rows
to record and a stop rule ("record r's column c at or below a value"). The
plan is flown by the compiled loop (orchestrator/builds/native_loop/stepper.c,
through ctypes, which releases the GIL for the whole flight) when
build/trajmatch_stepper.so is current, else by `_fly_python`, the same
algorithm call for call: both give the same numbers bit for bit
(tests/fmi/test_stepping.py). TRAJMATCH_LOOP=c|python|auto (default auto)
chooses; `c` fails when the library is missing.
"""

import ctypes
from ctypes import POINTER, Structure, addressof, byref, c_double, c_int32, c_int64, c_void_p
from dataclasses import dataclass, field

import numpy as np
from fmpy.fmi2 import fmi2Boolean, fmi2Real, fmi2String, fmi2ValueReference

from ..errors import RunError
from .loop import load_loop_library, loop_variable_problem, wanted_loop

FMI_WARNING = 1
DONE, STOPPED, FULL, FAILED, NO_RECORDING, BAD_PLAN = range(6)
CALL_NAMES = {1: "doStep", 2: "getReal", 3: "setReal", 4: "reset", 5: "setupExperiment", 6: "setBoolean",
              7: "setString", 8: "enterInitializationMode", 9: "exitInitializationMode", 10: "setReal"}
DO_STEP, GET_REAL, SET_REAL = 1, 2, 3
RESET, SETUP_EXPERIMENT, SET_BOOLEAN, SET_STRING, ENTER_INITIALIZATION, EXIT_INITIALIZATION = 4, 5, 6, 7, 8, 9
START_SET_REAL = 10
START_CALLS = (RESET, SETUP_EXPERIMENT, SET_BOOLEAN, SET_STRING, START_SET_REAL, ENTER_INITIALIZATION,
               EXIT_INITIALIZATION)
"""The calls of a unit's start (Start), each named as fmpy names it."""
CHUNK_ROWS = 4096
"""Rows preallocated for a flight of unknown length (doubled when reached)."""


def loop_kind() -> str:
    """c or python: the loop TRAJMATCH_LOOP asks for (auto: c when the library is current)."""
    problem = loop_variable_problem()   # the CLI refuses it before a command starts (exit 2)
    if problem:
        raise RunError(problem)
    wanted = wanted_loop()
    if wanted == "python":
        return "python"
    if load_loop_library() is not None:
        return "c"
    if wanted == "c":
        raise RunError("TRAJMATCH_LOOP = 'c' but build/trajmatch_stepper.so is missing or stale "
                       "(run `trajmatch build`)")
    return "python"


class Port:
    """A set of Real variables of one live instance, read or written with one call."""

    def __init__(self, instance, names: tuple[str, ...]):
        variables = instance.session.variables
        missing = [n for n in names if n not in variables]
        if missing:
            raise RunError(f"{instance.name}: the FMU {instance.session.fmu_path} has no "
                           f"variable {', '.join(missing)}")
        self.instance = instance
        self.names = tuple(names)
        self.width = len(self.names)
        self.vrs = (fmi2ValueReference * self.width)(*[variables[n].valueReference for n in self.names])
        self.buffer = (fmi2Real * self.width)()
        self.array = np.frombuffer(self.buffer, dtype=np.float64) if self.width else np.zeros(0)
        self.component = instance.component
        self._get, self._set = instance.raw("fmi2GetReal"), instance.raw("fmi2SetReal")

    def read(self) -> int:
        return self._get(self.component, self.vrs, self.width, self.buffer)

    def write(self) -> int:
        return self._set(self.component, self.vrs, self.width, self.buffer)


class Start:
    """How a unit starts a flight, as the master did it through fmpy, call for call:
    fmi2Reset (unless the instance is fresh), fmi2SetupExperiment(no tolerance, t = 0,
    no stop time), fmi2SetBoolean and fmi2SetString one variable at a time, one
    fmi2SetReal of every Real, fmi2EnterInitializationMode, fmi2ExitInitializationMode.

    The value references' arrays are kept while the parameters' names stay the same; each
    flight sets the values (`prepare`).
    """

    def __init__(self, instance):
        self.instance = instance
        self.fresh = False
        self._key: tuple = ()
        self._strings: list[bytes] = []
        raw = instance.raw
        self._functions = {name: raw(f"fmi2{name}") for name in (
            "Reset", "SetupExperiment", "SetBoolean", "SetString", "SetReal", "EnterInitializationMode",
            "ExitInitializationMode")}
        self._c = None

    def prepare(self, typed: dict[str, dict], fresh: bool) -> "Start":
        """Set this flight's values ({Real|Boolean|String: {vr: value}}, strings as str)."""
        key = (tuple(typed["Real"]), tuple(typed["Boolean"]), tuple(typed["String"]))
        if key != self._key:
            self._key = key
            self.real_vrs = (fmi2ValueReference * max(len(key[0]), 1))(*key[0])
            self.reals = (fmi2Real * max(len(key[0]), 1))()
            self.boolean_vrs = (fmi2ValueReference * max(len(key[1]), 1))(*key[1])
            self.booleans = (fmi2Boolean * max(len(key[1]), 1))()
            self.string_vrs = (fmi2ValueReference * max(len(key[2]), 1))(*key[2])
            self.strings = (fmi2String * max(len(key[2]), 1))()
            self.counts = (len(key[0]), len(key[1]), len(key[2]))
            self._c = None
        if key[0]:
            self.reals[:len(key[0])] = list(typed["Real"].values())
        for i, value in enumerate(typed["Boolean"].values()):
            self.booleans[i] = int(value)
        self._strings = [value.encode("utf-8") for value in typed["String"].values()]
        for i, value in enumerate(self._strings):
            self.strings[i] = value
        self.fresh = fresh
        return self

    def call_all(self, unit: int) -> None:
        """The start in Python (the Python loop's, call for call as the compiled one)."""
        f, component = self._functions, self.instance.component
        n_reals, n_booleans, n_strings = self.counts
        one_vr, one_boolean, one_string = fmi2ValueReference * 1, fmi2Boolean * 1, fmi2String * 1

        def check(call: int, status: int) -> None:
            if status > FMI_WARNING:
                raise _Ended(FAILED, unit, call, status)

        if not self.fresh:
            check(RESET, f["Reset"](component))
        check(SETUP_EXPERIMENT, f["SetupExperiment"](component, 0, 0.0, 0.0, 0, 0.0))
        for i in range(n_booleans):
            check(SET_BOOLEAN, f["SetBoolean"](component, one_vr(self.boolean_vrs[i]), 1,
                                               one_boolean(self.booleans[i])))
        for i in range(n_strings):
            check(SET_STRING, f["SetString"](component, one_vr(self.string_vrs[i]), 1, one_string(self.strings[i])))
        check(START_SET_REAL, f["SetReal"](component, self.real_vrs, n_reals, self.reals))
        check(ENTER_INITIALIZATION, f["EnterInitializationMode"](component))
        check(EXIT_INITIALIZATION, f["ExitInitializationMode"](component))

    def c_start(self, unit: int) -> "_Start":
        """The compiled loop's tm_start (kept while the names stay; reset set per flight)."""
        if self._c is None:
            f = self._functions
            n_reals, n_booleans, n_strings = self.counts
            self._c = _Start(unit, n_booleans, n_strings, n_reals, None, *[_address(f[name]) for name in (
                "SetupExperiment", "SetBoolean", "SetString", "EnterInitializationMode", "ExitInitializationMode")],
                addressof(self.boolean_vrs), addressof(self.booleans), addressof(self.string_vrs),
                addressof(self.strings), addressof(self.real_vrs), addressof(self.reals))
        self._c.reset = None if self.fresh else _address(self._functions["Reset"])
        return self._c


@dataclass(frozen=True)
class Move:
    """A connection: input slot <- an output port's value, or row k of a recorded column."""

    slot: int
    port: int = -1                   # the source port (its value `index`), or
    index: int = 0
    column: np.ndarray | None = None  # a recorded channel, one value per grid point


@dataclass(frozen=True)
class Record:
    """Row k of one trajectory: the port's first `width` values (read first if read_first)."""

    port: int
    width: int
    read_first: bool = False


@dataclass
class FlightPlan:
    """Units stepped in order; ports read before the first step (pre), at each grid point
    before the inputs are written (before) and after each step (after)."""

    units: list = field(default_factory=list)          # FmuInstance, doStep order
    ports: list[Port] = field(default_factory=list)
    pre: list[int] = field(default_factory=list)
    before: list[int] = field(default_factory=list)
    inputs: list[tuple[int, tuple[Move, ...]]] = field(default_factory=list)
    records: list[Record] = field(default_factory=list)
    after: list[int] = field(default_factory=list)
    stop: tuple[int, int, float] | None = None         # (record, column, stop at or below)
    starts: list[tuple[int, Start]] = field(default_factory=list)
    """(unit, its Start) flown before the first read; set again for every flight (empty: the
    units were initialised already)."""
    compiled: tuple | None = field(default=None, repr=False, compare=False)
    """The C plan, built on the first compiled flight: units, ports, inputs and records are
    fixed from then on (the stop rule, step and rows are set again for every flight)."""

    def unit(self, instance) -> int:
        if instance not in self.units:
            self.units.append(instance)
        return self.units.index(instance)

    def port(self, instance, names) -> int:
        self.unit(instance)
        self.ports.append(Port(instance, tuple(names)))
        return len(self.ports) - 1


@dataclass
class Flown:
    """What a flight produced: each record's rows (recorded x width) and how it ended."""

    rows: list[np.ndarray]
    end: int                 # DONE, STOPPED, FAILED or NO_RECORDING
    unit: int = -1           # of a failure
    call: int = 0
    status: int = 0
    time: float = 0.0

    @property
    def ok(self) -> bool:
        return self.end in (DONE, STOPPED)

    def problem(self, plan: FlightPlan, status_names) -> str:
        """What failed, in the master's words: the FMU's own log, else the call's status."""
        instance = plan.units[self.unit]
        if self.end == NO_RECORDING:
            return f"the recorded trajectory ends before t = {self.time:.4g} s"
        said = instance.log_text() or f"{CALL_NAMES[self.call]} returned {status_names[self.status]}"
        if self.failed_at_start:
            return said
        return f"{said} (at t = {self.time:.4g} s)"

    @property
    def failed_at_start(self) -> bool:
        """A call of a unit's start failed (nothing was recorded)."""
        return self.end == FAILED and self.call in START_CALLS


def fly(plan: FlightPlan, step: float, last: int, kind: str | None = None) -> Flown:
    """Fly grid points 0..last (fewer if the stop rule holds or a call fails)."""
    capacity = min(last, CHUNK_ROWS) + 1
    rows = [np.empty((capacity, record.width)) for record in plan.records]
    if (kind or loop_kind()) == "c":
        return _fly_c(plan, step, last, rows)
    return _fly_python(plan, step, last, rows)


def _grown(rows: list[np.ndarray]) -> list[np.ndarray]:
    return [np.concatenate([r, np.empty_like(r)]) for r in rows]


class _Ended(Exception):
    """A call of the Python loop failed: how the flight ends."""

    def __init__(self, end: int, unit: int, call: int = 0, status: int = 0):
        super().__init__(end)
        self.end, self.unit, self.call, self.status = end, unit, call, status


class _PythonLoop:
    """The loop of native_loop/stepper.c, in Python (no compiler needed), function for function."""

    def __init__(self, plan: FlightPlan, step: float, rows: list[np.ndarray]):
        self.plan, self.step, self.rows = plan, step, rows
        self.do_steps = [(instance.raw("fmi2DoStep"), instance.component) for instance in plan.units]
        self.k = 0
        self.recorded = 0

    def _unit_of(self, port: int) -> int:
        return self.plan.units.index(self.plan.ports[port].instance)

    def read_all(self, ports: list[int]) -> None:
        for p in ports:
            if (status := self.plan.ports[p].read()) > FMI_WARNING:
                raise _Ended(FAILED, self._unit_of(p), GET_REAL, status)

    def write_inputs(self) -> None:
        ports, k = self.plan.ports, self.k
        for p, moves in self.plan.inputs:
            array = ports[p].array
            for move in moves:
                if move.column is None:
                    array[move.slot] = ports[move.port].array[move.index]
                elif k < len(move.column):
                    array[move.slot] = move.column[k]
                else:
                    raise _Ended(NO_RECORDING, self._unit_of(p))
            if (status := ports[p].write()) > FMI_WARNING:
                raise _Ended(FAILED, self._unit_of(p), SET_REAL, status)

    def record_row(self) -> None:
        for r, record in enumerate(self.plan.records):
            port = self.plan.ports[record.port]
            if record.read_first:
                self.read_all([record.port])
            self.rows[r][self.k] = port.array[:record.width]
        self.recorded = self.k + 1

    def stop_rule_holds(self) -> bool:
        if self.plan.stop is None or self.k == 0:
            return False
        r, column, at_or_below = self.plan.stop
        return bool(self.rows[r][self.k, column] <= at_or_below)

    def step_all(self) -> None:
        t = self.k * self.step
        for u, (do_step, component) in enumerate(self.do_steps):
            if (status := do_step(component, t, self.step, 1)) > FMI_WARNING:
                raise _Ended(FAILED, u, DO_STEP, status)

    def run(self, last: int) -> int:
        plan = self.plan
        for unit, start in plan.starts:
            start.call_all(unit)
        self.read_all(plan.pre)
        while True:
            self.read_all(plan.before)
            self.write_inputs()
            self.record_row()
            if self.k == last:
                return DONE
            if self.stop_rule_holds():
                return STOPPED
            self.step_all()
            self.k += 1
            self.read_all(plan.after)
            if self.rows and self.k == len(self.rows[0]):
                self.rows = _grown(self.rows)


def _fly_python(plan: FlightPlan, step: float, last: int, rows: list[np.ndarray]) -> Flown:
    loop = _PythonLoop(plan, step, rows)
    try:
        end = loop.run(last)
    except _Ended as ended:
        return Flown([r[:loop.recorded] for r in loop.rows], ended.end, ended.unit, ended.call, ended.status,
                     loop.k * step)
    return Flown([r[:loop.recorded] for r in loop.rows], end)


# ---- the compiled loop's plan (the C structs of native_loop/stepper.c) ---------------

class _Unit(Structure):
    _fields_ = [("component", c_void_p), ("do_step", c_void_p), ("get_real", c_void_p), ("set_real", c_void_p)]


class _Port(Structure):
    _fields_ = [("unit", c_int32), ("n", c_int32), ("vrs", c_void_p), ("values", c_void_p)]


class _Move(Structure):
    _fields_ = [("slot", c_int32), ("pad", c_int32), ("source", c_void_p), ("stride", c_int64), ("rows", c_int64)]


class _Input(Structure):
    _fields_ = [("port", c_int32), ("first", c_int32), ("count", c_int32), ("pad", c_int32)]


class _Record(Structure):
    _fields_ = [("port", c_int32), ("read_first", c_int32), ("width", c_int32), ("pad", c_int32),
                ("rows", c_void_p)]


class _Start(Structure):
    _fields_ = [("unit", c_int32), ("n_booleans", c_int32), ("n_strings", c_int32), ("n_reals", c_int32),
                ("reset", c_void_p), ("setup_experiment", c_void_p), ("set_boolean", c_void_p),
                ("set_string", c_void_p), ("enter_initialization", c_void_p), ("exit_initialization", c_void_p),
                ("boolean_vrs", c_void_p), ("booleans", c_void_p), ("string_vrs", c_void_p), ("strings", c_void_p),
                ("real_vrs", c_void_p), ("reals", c_void_p)]


class _Plan(Structure):
    _fields_ = [("units", POINTER(_Unit)), ("ports", POINTER(_Port)), ("pre", POINTER(c_int32)),
                ("before", POINTER(c_int32)), ("inputs", POINTER(_Input)), ("moves", POINTER(_Move)),
                ("records", POINTER(_Record)), ("after", POINTER(c_int32)),
                ("n_units", c_int32), ("n_ports", c_int32), ("n_pre", c_int32), ("n_before", c_int32),
                ("n_inputs", c_int32), ("n_moves", c_int32), ("n_records", c_int32), ("n_after", c_int32),
                ("step", c_double), ("last", c_int64), ("capacity", c_int64),
                ("stop_record", c_int32), ("stop_column", c_int32), ("stop_at_or_below", c_double),
                ("k", c_int64), ("recorded", c_int64), ("started", c_int32),
                ("failed_unit", c_int32), ("failed_call", c_int32), ("failed_status", c_int32),
                ("failed_time", c_double), ("starts", POINTER(_Start)), ("n_starts", c_int32), ("pad", c_int32)]


def _address(function) -> int:
    return ctypes.cast(function, c_void_p).value or 0


def _indices(values: list[int]):
    return (c_int32 * max(len(values), 1))(*values)


def _c_plan(plan: FlightPlan) -> tuple[_Plan, list]:
    """The ctypes plan and what it points into (kept with it); flight fields unset."""
    units = (_Unit * len(plan.units))(*[
        _Unit(u.component, *[_address(u.raw(f"fmi2{name}")) for name in ("DoStep", "GetReal", "SetReal")])
        for u in plan.units])
    ports = (_Port * max(len(plan.ports), 1))(*[
        _Port(plan.units.index(p.instance), p.width, addressof(p.vrs), addressof(p.buffer)) for p in plan.ports])
    moves: list[_Move] = []
    inputs: list[_Input] = []
    keep: list = [units, ports]
    for p, port_moves in plan.inputs:
        inputs.append(_Input(p, len(moves), len(port_moves), 0))
        for move in port_moves:
            if move.column is None:
                source = plan.ports[move.port]
                moves.append(_Move(move.slot, 0, addressof(source.buffer) + 8 * move.index, 0, 0))
            else:
                column = move.column
                keep.append(column)
                stride = column.strides[0] // column.itemsize
                moves.append(_Move(move.slot, 0, column.ctypes.data, stride, len(column)))
    records = (_Record * max(len(plan.records), 1))(*[
        _Record(r.port, int(r.read_first), r.width, 0, None) for r in plan.records])
    c_moves = (_Move * max(len(moves), 1))(*moves)
    c_inputs = (_Input * max(len(inputs), 1))(*inputs)
    pre, before, after = _indices(plan.pre), _indices(plan.before), _indices(plan.after)
    keep += [records, c_moves, c_inputs, pre, before, after]
    c = _Plan(units, ports, pre, before, c_inputs, c_moves, records, after,
              len(plan.units), len(plan.ports), len(plan.pre), len(plan.before), len(inputs), len(moves),
              len(plan.records), len(plan.after))
    return c, keep


def _start(c: _Plan, plan: FlightPlan, step: float, last: int, rows: list[np.ndarray]) -> None:
    """Set a C plan's flight fields for a new flight."""
    c.step, c.last, c.capacity = step, last, len(rows[0]) if rows else last + 1
    c.stop_record, c.stop_column, c.stop_at_or_below = plan.stop if plan.stop is not None else (-1, 0, 0.0)
    c.k = c.recorded = c.started = 0
    c.failed_unit, c.failed_call, c.failed_status, c.failed_time = -1, 0, 0, 0.0
    for r, array in enumerate(rows):
        c.records[r].rows = array.ctypes.data
    c.n_starts = len(plan.starts)
    if len(plan.starts) == 1:
        unit, start = plan.starts[0]
        c.starts = ctypes.pointer(start.c_start(unit))
    elif plan.starts:
        c.starts = (_Start * len(plan.starts))(*[start.c_start(unit) for unit, start in plan.starts])
    else:
        c.starts = None


def _fly_c(plan: FlightPlan, step: float, last: int, rows: list[np.ndarray]) -> Flown:
    library = load_loop_library()
    if library is None:
        raise RunError("the compiled stepping loop build/trajmatch_stepper.so is missing or stale")
    for r, record in enumerate(plan.records):
        if not rows[r].flags.c_contiguous or record.width > plan.ports[record.port].width:
            raise RunError("stepping plan: a record's rows must be C-contiguous and fit its port")
    if plan.compiled is None:
        plan.compiled = _c_plan(plan)
    c = plan.compiled[0]
    _start(c, plan, step, last, rows)
    while True:
        end = library.tm_run(byref(c))
        if end != FULL:
            break
        rows = _grown(rows)
        for r, array in enumerate(rows):
            c.records[r].rows = array.ctypes.data
        c.capacity = len(rows[0])
    if end == BAD_PLAN:
        raise RunError("stepping plan refused by the compiled loop (an index out of range)")
    recorded = [r[:c.recorded] for r in rows]
    if end in (DONE, STOPPED):
        return Flown(recorded, end)
    return Flown(recorded, end, c.failed_unit, c.failed_call, c.failed_status, c.failed_time)
