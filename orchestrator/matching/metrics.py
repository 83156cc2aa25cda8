"""Tracking error J and the SMM measure epsilon (docs/method.md, "Measures of the match").

    J = integral (x - x~)^T W (x - x~) dt = r . r  (trapezoid on the grid; r: orchestrator.matching.residual)
    epsilon_i = max_t | k_i (x_i - x~_i) |,  k_i = 1 / max_t |x~_i|
Channels are the 11 states in rv6dof.frames.STATE_NAMES order.
"""

import numpy as np

from rv6dof.frames import STATE_NAMES

from .residual import residual_channels, residual_vector


def cost_of(residual: np.ndarray, channels: np.ndarray, bins: np.ndarray | None = None
            ) -> tuple[float, np.ndarray]:
    """(J, J per channel) from the residual r and its channel indices: J = r . r, J_c = sum of
    r_k^2 over channel c's elements (orchestrator.matching.residual).

    bins: `channels` as int64, given when every index is >= 0 (precomputed by a caller that
    scores many residuals with the same channels)."""
    squares = np.asarray(residual, dtype=float) ** 2
    if bins is None:
        kept = channels >= 0
        bins, squares_kept = np.asarray(channels, dtype=np.int64)[kept], squares[kept]
    else:
        squares_kept = squares
    per_channel = np.bincount(bins, squares_kept, minlength=len(STATE_NAMES))[:len(STATE_NAMES)]
    return float(squares.sum()), per_channel


def tracking_error(times: np.ndarray, target: np.ndarray, candidate: np.ndarray,
                   weights) -> tuple[float, np.ndarray]:
    """(J, J per channel) for state arrays of shape (n, 11) on the same grid, from the residual."""
    return cost_of(residual_vector(times, target, candidate, weights), residual_channels(len(times), weights))


def smm_epsilon(target: np.ndarray, candidate: np.ndarray, weights) -> tuple[float, np.ndarray]:
    """(overall epsilon, epsilon per channel) as fractions.

    The overall value is the max over weighted channels (k_i = 0 elsewhere:
    positions and attitude angles are not matched, as in the method). A
    channel whose target is identically zero gets epsilon 0 if matched exactly,
    else inf.
    """
    difference = np.max(np.abs(candidate - target), axis=0)
    return epsilon_from_scales(epsilon_scales(target), difference, np.asarray(weights) > 0)


def epsilon_scales(target: np.ndarray) -> np.ndarray:
    """max_t |x~_i| per channel: 1 / k_i of smm_epsilon."""
    return np.max(np.abs(target), axis=0)


def epsilon_from_scales(scale: np.ndarray, difference: np.ndarray, weighted: np.ndarray
                        ) -> tuple[float, np.ndarray]:
    """smm_epsilon from the target's epsilon_scales, max_t |x_i - x~_i| and the weighted
    channels' mask."""
    with np.errstate(divide="ignore", invalid="ignore"):
        per_channel = np.where(scale > 0, difference / np.where(scale > 0, scale, 1.0),
                               np.where(difference > 0, np.inf, 0.0))
    chosen = per_channel[weighted]
    return (float(chosen.max()) if chosen.size else 0.0), per_channel
