"""Tracking error J and the SMM measure epsilon (docs/method.md, "Measures of the match").

    J = integral (x - x~)^T W (x - x~) dt         (trapezoid on the grid)
    epsilon_i = max_t | k_i (x_i - x~_i) |,  k_i = 1 / max_t |x~_i|
Channels are the 11 states in rv6dof.frames.STATE_NAMES order.
"""

import numpy as np


def tracking_error(times: np.ndarray, target: np.ndarray, candidate: np.ndarray,
                   weights) -> tuple[float, np.ndarray]:
    """(J, J per channel) for state arrays of shape (n, 11) on the same grid."""
    error = candidate - target
    per_channel = np.trapezoid(error**2, times, axis=0) * np.asarray(weights, dtype=float)
    return float(per_channel.sum()), per_channel


def smm_epsilon(target: np.ndarray, candidate: np.ndarray, weights) -> tuple[float, np.ndarray]:
    """(overall epsilon, epsilon per channel) as fractions.

    The overall value is the max over weighted channels (k_i = 0 elsewhere:
    positions and attitude angles are not matched, as in the method). A
    channel whose target is identically zero gets epsilon 0 if matched exactly,
    else inf.
    """
    scale = np.max(np.abs(target), axis=0)
    difference = np.max(np.abs(candidate - target), axis=0)
    with np.errstate(divide="ignore", invalid="ignore"):
        per_channel = np.where(scale > 0, difference / np.where(scale > 0, scale, 1.0),
                               np.where(difference > 0, np.inf, 0.0))
    weighted = per_channel[np.asarray(weights) > 0]
    return (float(weighted.max()) if weighted.size else 0.0), per_channel
