"""The fmpy master for a system of FMUs with connections (docs/method.md, "Three-FMU system").

Components are of two kinds:
- dynamic: the vehicles (states integrated by doStep); their outputs at t_k are
  read after the step that reached t_k;
- algebraic: the components given by `fmu:` (the thrust law), whose outputs
  follow their inputs at once (direct feed-through).

One communication step from t_k to t_k+1 = (k + 1) h (Jacobi, as ecos and
libcosim step by default):
 1. every output is read at t_k (the algebraic components' outputs follow the
    inputs written at t_k-1) before any input is written;
 2. every input is written from those values (the recorded component's row k);
 3. every live component does doStep(t_k, h); the dynamic ones are read at t_k+1.
Jacobi: no algebraic loop can arise, the result does not depend on the order
of components or connections, and it is what the SSP hosts do, so an exported
system flies the same numbers. The price: a signal that passes through an
algebraic component arrives one step late. The thrust over [t_k, t_k+1] is
T(t_k-1) = clamp(m(t_k-1) a_ref(t_k-1) - F_Ax_aero(t_k-1), 0, T_max), 0 over the
first step. The algebraic components are still initialised and stepped in
topological order. One component may be `recorded`: flown before, alone, its
outputs replayed row by row (the reference).

The loop calls the FMUs' own fmi2SetReal/fmi2GetReal/fmi2DoStep (ctypes) on
preallocated arrays, as FmuInstance.run does.
"""

from dataclasses import dataclass

import numpy as np
from fmpy.fmi2 import fmi2Real, fmi2ValueReference

from ..errors import RunError
from .master import _CHUNK_ROWS, FMI_WARNING, STATUS_NAMES, FmuInstance, Trajectory


@dataclass
class _Port:
    """Reads or writes a set of Real variables of one live instance through one ctypes call."""

    instance: FmuInstance
    names: tuple[str, ...]

    def __post_init__(self):
        variables = self.instance.session.variables
        missing = [n for n in self.names if n not in variables]
        if missing:
            raise RunError(f"{self.instance.name}: the FMU {self.instance.session.fmu_path} has no "
                           f"variable {', '.join(missing)}")
        width = len(self.names)
        self.width = width
        self.vrs = (fmi2ValueReference * width)(*[variables[n].valueReference for n in self.names])
        self.buffer = (fmi2Real * width)()
        self.array = np.frombuffer(self.buffer, dtype=np.float64)
        component = instance_component(self.instance)
        get, set_ = self.instance._raw("fmi2GetReal"), self.instance._raw("fmi2SetReal")
        self.read = lambda: get(component, self.vrs, width, self.buffer)
        self.write = lambda: set_(component, self.vrs, width, self.buffer)


def instance_component(instance: FmuInstance):
    return instance._slave.component


@dataclass(frozen=True)
class SystemFlight:
    """What one system run produced: each live component's outputs on the grid."""

    trajectories: dict          # component -> Trajectory (n_reached + 1 rows)
    ok: bool
    message: str = ""


class SystemMaster:
    """Steps live FMU instances connected to each other and to a recorded component."""

    def __init__(self, dynamic: dict[str, FmuInstance], algebraic: dict[str, FmuInstance],
                 order: tuple[str, ...], connections, recorded: str | None = None):
        self.dynamic, self.algebraic = dynamic, algebraic
        self.order = order
        self.connections = tuple(connections)
        self.recorded = recorded

    def run(self, parameters: dict[str, dict], outputs: dict[str, tuple[str, ...]], step: float,
            n_steps: int, recorded: Trajectory | None = None) -> SystemFlight:
        """Initialise every live component with its parameters, then fly n_steps steps.

        outputs: the names to record per live component (connected outputs are read anyway).
        recorded: the recorded component's trajectory (its rows 0..n_steps feed its connections).
        """
        live = {**self.dynamic, **self.algebraic}
        for name, instance in live.items():
            problem = instance.initialise(parameters[name])
            if problem:
                return self._failed(live, outputs, f"{name}: {problem}")
        out_ports, in_ports, moves = self._ports(live, outputs, recorded)
        self._fresh: dict = {}
        rows = {name: np.empty((min(n_steps, _CHUNK_ROWS) + 1, len(outputs[name]))) for name in live}
        dynamic_ports = [out_ports[n] for n in self.dynamic]
        for port in dynamic_ports:
            port.read()
        problem, k = None, 0
        while True:
            self._transfer(k, out_ports, in_ports, moves, rows)
            if k == n_steps:
                break
            t = k * step
            for name, instance in live.items():
                status = instance._raw("fmi2DoStep")(instance_component(instance), t, step, 1)
                if status > FMI_WARNING:
                    problem = f"{name}: " + (instance.log_text() or f"doStep returned {STATUS_NAMES[status]}") \
                        + f" (at t = {t:.4g} s)"
                    break
            if problem:
                break
            k += 1
            for port in dynamic_ports:
                port.read()
            if k == len(next(iter(rows.values()))):
                rows = {name: np.concatenate([r, np.empty_like(r)]) for name, r in rows.items()}
        count = k + 1 if problem is None else k + 1
        times = np.arange(count) * step
        trajectories = {name: Trajectory(tuple(outputs[name]), times, rows[name][:count, :].copy())
                        for name in live}
        return SystemFlight(trajectories, problem is None, problem or "")

    def _ports(self, live, outputs, recorded):
        """Output and input ports per live component, and the moves each connection makes."""
        connected_out: dict[str, list[str]] = {name: list(outputs[name]) for name in live}
        for c in self.connections:
            if c.source in live and c.output not in connected_out[c.source]:
                connected_out[c.source].append(c.output)
        out_ports = {name: _Port(live[name], tuple(names)) for name, names in connected_out.items()}
        inputs: dict[str, list[str]] = {name: [] for name in live}
        for c in self.connections:
            if c.destination in live:
                inputs[c.destination].append(c.input)
        in_ports = {name: _Port(live[name], tuple(names)) for name, names in inputs.items() if names}
        moves: dict[str, list] = {name: [] for name in live}
        for c in self.connections:
            if c.destination not in live:
                continue
            slot = inputs[c.destination].index(c.input)
            if c.source == self.recorded:
                if recorded is None:
                    raise RunError(f"{c}: the recorded component {c.source!r} has no recording")
                moves[c.destination].append((slot, recorded.channel(c.output), None))
            else:
                port = out_ports[c.source]
                moves[c.destination].append((slot, port.array, port.names.index(c.output)))
        return out_ports, in_ports, moves

    def _transfer(self, k, out_ports, in_ports, moves, rows) -> None:
        """Jacobi at t_k: every output is read before any input is written (the algebraic
        components' outputs still follow the inputs written at t_k-1), then every input is
        written; row k records each algebraic component as read after its new inputs."""
        for name in self.order:
            out_ports[name].read()
        for name in (*self.order, *self.dynamic):
            self._set_inputs(name, k, in_ports, moves)
        for name, r in rows.items():
            port = out_ports[name]
            if name in self.algebraic:
                fresh = _Port(port.instance, port.names[:r.shape[1]]) if k == 0 else self._fresh[name]
                self._fresh[name] = fresh
                fresh.read()
                r[k] = fresh.array
            else:
                r[k] = port.array[:r.shape[1]]

    @staticmethod
    def _set_inputs(name, k, in_ports, moves) -> None:
        port = in_ports.get(name)
        if port is None:
            return
        array = port.array
        for slot, source, index in moves[name]:
            array[slot] = source[k] if index is None else source[index]
        port.write()

    def _failed(self, live, outputs, message: str) -> SystemFlight:
        empty = {name: Trajectory(tuple(outputs[name]), np.zeros(0), np.zeros((0, len(outputs[name]))))
                 for name in live}
        return SystemFlight(empty, False, message)
