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

The flight is a stepping plan (orchestrator/fmi/stepping.py) flown by the
compiled loop or its Python twin, as FmuInstance.run does: the FMUs' own
fmi2SetReal/fmi2GetReal/fmi2DoStep on preallocated arrays, every status checked.
"""

from dataclasses import dataclass

import numpy as np

from ..errors import RunError
from .master import STATUS_NAMES, FmuInstance, Trajectory
from .stepping import FlightPlan, Move, Port, Record, fly

_Port = Port
"""The name this module gave Port before orchestrator/fmi/stepping.py."""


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
        plan = self._plan(live, outputs, recorded)
        flown = fly(plan, step, n_steps)
        times = np.arange(len(flown.rows[0])) * step
        trajectories = {name: Trajectory(tuple(outputs[name]), times, rows.copy())
                        for name, rows in zip(live, flown.rows, strict=True)}
        if flown.ok:
            return SystemFlight(trajectories, True)
        name = list(live)[flown.unit]
        return SystemFlight(trajectories, False, f"{name}: {flown.problem(plan, STATUS_NAMES)}")

    def _plan(self, live, outputs, recorded) -> FlightPlan:
        """The flight as a stepping plan: doStep in live order; the dynamic components read
        before the first step and after each; at t_k every output of the algebraic ones is
        read (in order) before any input is written (Jacobi); row k records each algebraic
        component as read after its new inputs (its own port, read again)."""
        plan = FlightPlan()
        for instance in live.values():
            plan.unit(instance)
        connected_out: dict[str, list[str]] = {name: list(outputs[name]) for name in live}
        for c in self.connections:
            if c.source in live and c.output not in connected_out[c.source]:
                connected_out[c.source].append(c.output)
        out_ports = {name: plan.port(live[name], names) for name, names in connected_out.items()}
        inputs: dict[str, list[str]] = {name: [] for name in live}
        for c in self.connections:
            if c.destination in live:
                inputs[c.destination].append(c.input)
        in_ports = {name: plan.port(live[name], names) for name, names in inputs.items() if names}
        moves: dict[str, list[Move]] = {name: [] for name in live}
        for c in self.connections:
            if c.destination not in live:
                continue
            slot = inputs[c.destination].index(c.input)
            if c.source == self.recorded:
                if recorded is None:
                    raise RunError(f"{c}: the recorded component {c.source!r} has no recording")
                moves[c.destination].append(Move(slot, column=recorded.channel(c.output)))
            else:
                port = out_ports[c.source]
                moves[c.destination].append(Move(slot, port, plan.ports[port].names.index(c.output)))
        plan.pre = plan.after = [out_ports[n] for n in self.dynamic]
        plan.before = [out_ports[n] for n in self.order]
        plan.inputs = [(in_ports[n], tuple(moves[n])) for n in (*self.order, *self.dynamic) if n in in_ports]
        for name in live:
            width = len(outputs[name])
            if name in self.algebraic:
                plan.records.append(Record(plan.port(live[name], connected_out[name][:width]), width, True))
            else:
                plan.records.append(Record(out_ports[name], width))
        return plan

    def _failed(self, live, outputs, message: str) -> SystemFlight:
        empty = {name: Trajectory(tuple(outputs[name]), np.zeros(0), np.zeros((0, len(outputs[name]))))
                 for name in live}
        return SystemFlight(empty, False, message)
