"""Initial state from flight conditions (docs/equations.md, "Initial state" and "Sign check")."""

from math import cos, sin


def initial_state(*, altitude_m: float, speed: float, flight_path_angle: float,
                  angle_of_attack: float, psi: float = 0.0, p_bar: float = 0.0,
                  q: float = 0.0, r: float = 0.0, x: float = 0.0, y: float = 0.0) -> tuple[float, ...]:
    """State from speed (m/s), flight-path angle gamma and pitch-plane angle of
    attack alpha (rad): theta = gamma + alpha, u = V cos(alpha), v = 0,
    w = V sin(alpha). Rates in rad/s, positions in m."""
    return (x, y, -altitude_m, psi, flight_path_angle + angle_of_attack,
            speed * cos(angle_of_attack), 0.0, speed * sin(angle_of_attack), p_bar, q, r)
