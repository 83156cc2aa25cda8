"""Frames, state layout and the nonrolling-frame direction cosine matrix.

Inertial frame I: flat, non-rotating Earth; i1, i2 horizontal, i3 down; origin
at sea level below the start point, so altitude h = -Z_o.

Nonrolling frame N: n1 on the symmetry axis toward the nose, reached from I by
a 3-2 sequence (yaw psi about i3, then pitch theta). N does not roll with the
body; the body spins about n1 at the body-fixed roll rate p_bar.

State x = (X_o, Y_o, Z_o, psi, theta, u, v, w, p_bar, q, r), SI units:
position of the reference point o in I (m), Euler angles of N (rad), velocity
of o in N components (m/s), body roll rate and the pitch/yaw rates of N
(rad/s). The roll rate of N itself is p = -r tan(theta) (not a state).
"""

from math import cos, sin

STATE_NAMES = ("X", "Y", "Z", "psi", "theta", "u", "v", "w", "p_bar", "q", "r")
STATE_UNITS = ("m", "m", "m", "rad", "rad", "m/s", "m/s", "m/s", "rad/s", "rad/s", "rad/s")
(IX, IY, IZ, IPSI, ITHETA, IU, IV, IW, IPBAR, IQ, IR) = range(11)


def dcm_nonrolling_to_inertial(psi: float, theta: float) -> tuple[tuple[float, ...], ...]:
    """C(psi, theta) with {i} = C {n}: inertial components from N components."""
    cp, sp, ct, st = cos(psi), sin(psi), cos(theta), sin(theta)
    return (
        (ct * cp, -sp, st * cp),
        (ct * sp, cp, st * sp),
        (-st, 0.0, ct),
    )
