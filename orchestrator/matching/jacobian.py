"""Finite differences of the residual in the scaled parameters z (each bound range = 1): one rule
for the optimiser's Jacobian, the identifiability sensitivities and the fits' bounds.

    forward   column i = (r(z + h e_i) - r(z)) / h, backward (-h) where z_i + h > 1 (an upper bound)
    central   column i = (r(z + h e_i) - r(z - h e_i)) / (2 h)

The divisor is the difference of the two points' i-th coordinates as the doubles they are, not
h or 2 h (z + h - (z - h) is 2 h to a rounding error). Pure computation.
"""

import numpy as np

SCHEMES = ("forward", "central")


def difference_points(z: np.ndarray, step: float, scheme: str) -> list[tuple[np.ndarray, ...]]:
    """Per parameter, the perturbed points: forward one (backward at the upper bound), central two."""
    z = np.asarray(z, dtype=float)
    eye = np.eye(len(z))
    if scheme == "central":
        return [(z + step * eye[i], z - step * eye[i]) for i in range(len(z))]
    if scheme != "forward":
        raise ValueError(f"difference scheme {scheme!r}: one of {', '.join(SCHEMES)}")
    return [(z + (step if z[i] + step <= 1.0 else -step) * eye[i],) for i in range(len(z))]


def slope(point_a: np.ndarray, r_a: np.ndarray, point_b: np.ndarray, r_b: np.ndarray) -> np.ndarray:
    """(r_a - r_b) / (a_i - b_i) along the one coordinate i in which the points differ."""
    i = int(np.argmax(np.abs(np.asarray(point_a) - np.asarray(point_b))))
    return (np.asarray(r_a) - np.asarray(r_b)) / (point_a[i] - point_b[i])

