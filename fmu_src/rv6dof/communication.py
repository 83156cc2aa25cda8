"""The doStep arguments the project's FMUs accept, one rule for the Python slaves
(fmu_src/RV6DOF.py, fmu_src/ThrustLaw.py); the native FMI layers
(fmu_src/native/cosimulation.c) check the same, in the same words.

A communication step size in (0, 1e9] s, and a communication point at the
instance's time (the start time, then where the last step ended) to 1e-9 of it
(at least 1e-9 s), with |t| <= 1e12 s.
"""

TIME_TOLERANCE = 1e-9
"""A doStep starts at the instance's time to 1e-9 of it (at least 1e-9 s), as the native layer."""
MAX_TIME_S = 1e12
"""|currentCommunicationPoint| at most (s), about 31,700 years."""
MAX_STEP_SIZE_S = 1e9
"""A communication step at most (s)."""


def step_size_problem(step_size: float) -> str | None:
    """Why `step_size` (s) is not a communication step size, or None."""
    if 0.0 < step_size <= MAX_STEP_SIZE_S:   # NaN fails too
        return None
    return f"fmi2DoStep: communication step size {step_size:g} s must be > 0 and finite"


def communication_point_problem(current_time: float, clock: float) -> str | None:
    """Why a doStep may not start at `current_time` (s) when the instance is at `clock` (s), or None."""
    if abs(current_time) <= MAX_TIME_S and abs(current_time - clock) <= TIME_TOLERANCE * max(1.0, abs(clock)):
        return None
    return (f"fmi2DoStep: currentCommunicationPoint {current_time:.17g} s is not this instance's time "
            f"{clock:.17g} s (the start time, or where the last step ended; |t| <= {MAX_TIME_S:g} s)")
