"""Gravity magnitude along +i3 (down)."""

EARTH_RADIUS_M = 6_356_766.0
"""Effective Earth radius of the US Standard Atmosphere 1976 (m)."""

STANDARD_GRAVITY = 9.80665
"""g0 (m/s^2)."""


def gravity(altitude_m: float, g0: float = STANDARD_GRAVITY, inverse_square: bool = True) -> float:
    """g(h) = g0 (R_e / (R_e + h))^2, or g0 when `inverse_square` is False (m/s^2)."""
    if not inverse_square:
        return g0
    ratio = EARTH_RADIUS_M / (EARTH_RADIUS_M + altitude_m)
    return g0 * ratio * ratio
