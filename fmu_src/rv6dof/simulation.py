"""Direct (non-FMI) flight of the model on a communication grid.

The same core the FMU steps, for tests, benchmarks and analysis. Time points
are start + n * step, never accumulated.
"""

from dataclasses import dataclass, field

from .domain import altitude_of
from .integrator import fly_step
from .model import FlightModel
from .propulsion import thrust_problem


@dataclass(frozen=True)
class Flight:
    """A flown trajectory: times (s), states, and why it stopped (None: reached the end).

    With a motor: the propellant left (kg) at each time and the burn-out time
    (s; None: it did not burn out)."""

    times: list[float]
    states: list[tuple[float, ...]]
    stop_reason: str | None
    propellant: list[float] = field(default_factory=list)
    burnout_time: float | None = None


def fly(state0, model: FlightModel, *, step: float, max_step: float | None = None,
        n_steps: int | None = None, stop_altitude: float | None = None,
        max_time: float = 1.0e4, thrust: float = 0.0) -> Flight:
    """Fly from state0 on a grid of `step` (s).

    Stops after n_steps, at the first grid point at or below stop_altitude (m),
    at max_time (s), or where the model's domain ends (stop_reason says why).
    """
    if n_steps is None and stop_altitude is None:
        raise ValueError("fly() needs n_steps or stop_altitude")
    motor = model.propellant is not None
    if motor and thrust_problem(thrust):
        raise ValueError(thrust_problem(thrust))
    max_step = step if max_step is None else max_step
    limit = n_steps if n_steps is not None else int(max_time / step)
    propellant = model.propellant.mass if model.propellant is not None else 0.0
    times, states, left = [0.0], [tuple(state0)], ([propellant] if motor else [])
    state, burnout = tuple(state0), None
    for n in range(1, limit + 1):
        result = fly_step(state, propellant, step, max_step, model, thrust)
        if result.burnout is not None:
            burnout = (n - 1) * step + result.burnout
        if result.problem:
            return Flight(times, states, result.problem, left, burnout)
        state, propellant = result.state, result.propellant
        times.append(n * step)
        states.append(state)
        if motor:
            left.append(propellant)
        if stop_altitude is not None and altitude_of(state, model.earth) <= stop_altitude:
            break
    return Flight(times, states, None, left, burnout)
