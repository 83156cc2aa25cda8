"""The matching problem's one residual vector r(theta) (docs/matching.md, "The residual").

For one experiment with a reference y~ sampled at times t_n and the candidate's
outputs y(t_n; theta) there, on every weighted channel c:

    r_{n,c} = sqrt(W_c q_n) (y_c(t_n; theta) - y~_c(t_n))

q_n are the trapezoid weights of the sample times (h/2 at the ends, h inside on
a uniform grid), so r . r = sum_c W_c integral (y_c - y~_c)^2 dt is the method's
J exactly (orchestrator.matching.metrics.tracking_error). The vector is flat,
time-major: element k belongs to channel `channels[k]` (an index into
rv6dof.frames.STATE_NAMES), which lets a channel factor f_c (normalised W,
output error) act as r_k sqrt(f_{channels[k]}). Several experiments stack
their vectors; the cost, its gradient 2 J_r^T r, the Gauss-Newton Hessian
2 J_r^T J_r and the Fisher information are all derived from it.
Pure computation.
"""

import numpy as np


def trapezoid_weights(times: np.ndarray) -> np.ndarray:
    """q_n with integral y dt = sum_n q_n y_n (the trapezoid rule on the sample times, s)."""
    times = np.asarray(times, dtype=float)
    q = np.zeros(len(times))
    if len(times) > 1:
        dt = np.diff(times)
        q[:-1] += dt / 2
        q[1:] += dt / 2
    return q


def weighted_channels(weights) -> np.ndarray:
    """Indices (STATE_NAMES order) of the channels with W_c > 0."""
    return np.flatnonzero(np.asarray(weights, dtype=float) > 0)


def residual_roots(times, weights) -> np.ndarray:
    """(n_times, n_weighted) sqrt(W_c q_n): the factors of residual_vector's elements."""
    channels = weighted_channels(weights)
    return np.sqrt(np.outer(trapezoid_weights(times), np.asarray(weights, dtype=float)[channels]))


def residual_from_roots(roots: np.ndarray, target_weighted: np.ndarray, candidate_weighted: np.ndarray
                        ) -> np.ndarray:
    """r from residual_roots and the weighted channels' columns of both state arrays."""
    return (roots * (candidate_weighted - target_weighted)).ravel()


def residual_vector(times, target: np.ndarray, candidate: np.ndarray, weights) -> np.ndarray:
    """r for states (n, 11) on the same sample times: sqrt(W_c q_n) (x_c - x~_c), time-major."""
    channels = weighted_channels(weights)
    return residual_from_roots(residual_roots(times, weights), np.asarray(target, dtype=float)[:, channels],
                               np.asarray(candidate, dtype=float)[:, channels])


def residual_channels(n_times: int, weights) -> np.ndarray:
    """The channel index (STATE_NAMES order) of every element of residual_vector's result."""
    return np.tile(weighted_channels(weights), n_times)


def with_factors(residual: np.ndarray, channels: np.ndarray, factors) -> np.ndarray:
    """r_k sqrt(f_{channels[k]}): the residual of the cost sum_c f_c J_c (factors None: r itself)."""
    if factors is None:
        return residual
    return residual * np.sqrt(np.asarray(factors, dtype=float)[channels])


def channel_errors(residual: np.ndarray, times, weights) -> np.ndarray:
    """(n_times, n_weighted) x_c - x~_c back from r: r_{n,c} / sqrt(W_c q_n) (inverse of residual_vector)."""
    root = residual_roots(times, weights)
    return np.asarray(residual, dtype=float).reshape(root.shape) / root
