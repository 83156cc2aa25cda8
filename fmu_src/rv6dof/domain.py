"""Where the nonrolling-frame model is valid.

The yaw rate psi' = r / cos(theta) is singular at theta = +-90 deg, and the
flat-Earth frame ends at the ground. A state outside this domain stops the
simulation with a reason instead of producing numbers.
"""

from math import cos, degrees, isfinite, radians

THETA_LIMIT_RAD = radians(89.5)
"""Largest |theta| accepted (rad): within 0.5 deg of the singularity the run stops."""

_COS_THETA_LIMIT = cos(THETA_LIMIT_RAD)


def domain_problem(state) -> str | None:
    """Why `state` is outside the model's domain, or None when it is inside."""
    theta = state[4]
    if not isfinite(sum(state)):
        return f"state is not finite: {tuple(state)}"
    if cos(theta) < _COS_THETA_LIMIT:
        return (f"pitch angle theta = {degrees(theta):.3f} deg is within "
                f"{90 - degrees(THETA_LIMIT_RAD):.1f} deg of the +-90 deg singularity "
                "of the nonrolling frame")
    if -state[2] < 0.0:
        return f"altitude {-state[2]:.1f} m is below the ground (0 m)"
    return None
