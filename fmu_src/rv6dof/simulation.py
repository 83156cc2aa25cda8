"""Direct (non-FMI) flight of the model on a communication grid.

The same core the FMU steps, for tests, benchmarks and analysis. Time points
are start + n * step, never accumulated.
"""

from dataclasses import dataclass

from .integrator import advance
from .model import FlightModel


@dataclass(frozen=True)
class Flight:
    """A flown trajectory: times (s), states, and why it stopped (None: reached the end)."""

    times: list[float]
    states: list[tuple[float, ...]]
    stop_reason: str | None


def fly(state0, model: FlightModel, *, step: float, max_step: float | None = None,
        n_steps: int | None = None, stop_altitude: float | None = None,
        max_time: float = 1.0e4, thrust: float = 0.0) -> Flight:
    """Fly from state0 on a grid of `step` (s).

    Stops after n_steps, at the first grid point at or below stop_altitude (m),
    at max_time (s), or where the model's domain ends (stop_reason says why).
    """
    if n_steps is None and stop_altitude is None:
        raise ValueError("fly() needs n_steps or stop_altitude")
    max_step = step if max_step is None else max_step
    limit = n_steps if n_steps is not None else int(max_time / step)
    times, states = [0.0], [tuple(state0)]
    state = tuple(state0)
    for n in range(1, limit + 1):
        state, problem = advance(state, step, max_step, model, thrust)
        if problem:
            return Flight(times, states, problem)
        times.append(n * step)
        states.append(state)
        if stop_altitude is not None and -state[2] <= stop_altitude:
            break
    return Flight(times, states, None)
