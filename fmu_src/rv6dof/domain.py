"""Where the nonrolling-frame model is valid.

The yaw rate psi' = r / cos(theta) is singular at theta = +-90 deg, and the
model ends at the ground. A state outside this domain stops the simulation
with a reason instead of producing numbers.
"""

from math import cos, degrees, isfinite, radians

from .earth import RoundEarth, from_centre, geodetic

THETA_LIMIT_RAD = radians(89.5)
"""Largest |theta| accepted (rad): within 0.5 deg of the singularity the run stops."""
GROUND_TOLERANCE_M = 1e-3
"""How far below the surface a round-Earth state may be (m) before it counts as
underground: the geodetic conversion's round-off, so a run can start on the
ground (altitude 0). The flat Earth's test is exact (-Z < 0)."""

_COS_THETA_LIMIT = cos(THETA_LIMIT_RAD)


def altitude_of(state, earth: RoundEarth | None) -> float:
    """Altitude of o (m): -Z on the flat Earth, the geodetic altitude on a round one."""
    if earth is None:
        return -state[2]
    return geodetic(earth, from_centre(earth, state[:3]))[1]


def domain_problem(state, earth: RoundEarth | None = None) -> str | None:
    """Why `state` is outside the model's domain, or None when it is inside."""
    theta = state[4]
    if not isfinite(sum(state)):
        return f"state is not finite: {tuple(state)}"
    if cos(theta) < _COS_THETA_LIMIT:
        return (f"pitch angle theta = {degrees(theta):.3f} deg is within "
                f"{90 - degrees(THETA_LIMIT_RAD):.1f} deg of the +-90 deg singularity "
                "of the nonrolling frame")
    if earth is None:
        if -state[2] < 0.0:
            return f"altitude {-state[2]:.1f} m is below the ground (0 m)"
        return None
    altitude = altitude_of(state, earth)
    if altitude < -GROUND_TOLERANCE_M:
        return f"altitude {altitude:.3f} m is below the ground (0 m)"
    return None
