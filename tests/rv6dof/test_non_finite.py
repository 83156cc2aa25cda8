"""A step never raises: values that overflow inside an RK4 stage end the run
with a reason (the FMU then returns fmi2Discard), whatever the parameters.
Before, a NaN reached floor() in a table lookup and raised, which pythonfmu
turns into fmi2Fatal."""

import math

import pytest

from rv6dof.integrator import advance
from rv6dof.model import FlightModel
from rv6dof.vehicle import MassProperties

from .helpers import example_model


@pytest.mark.parametrize("mass, state_change", [
    (MassProperties(1e-300, 0.0, 2.56, 22.477), {}),         # loads / m overflow
    (MassProperties(149.96, 0.0, 1e-300, 22.477), {}),       # roll damping / Ixx overflows
    (MassProperties(149.96, 0.0, 2.56, 22.477), {5: 1e200}),  # speed 1e200 m/s
    (MassProperties(149.96, 0.0, 2.56, 22.477), {8: 1e200}),  # spin 1e200 rad/s
])
def test_overflow_inside_a_step_is_a_reason_not_an_exception(mass, state_change):
    model, state0 = example_model()
    model = FlightModel(mass, model.aero, model.environment, model.reference_station)
    state = list(state0)
    for index, value in state_change.items():
        state[index] = value
    state = tuple(state)
    for _ in range(50):
        new_state, problem = advance(state, 0.01, 0.01, model)
        if problem:
            break
        state = new_state
    assert problem is not None and "not finite" in problem
    assert all(math.isfinite(x) for x in new_state)  # the last good state is kept
