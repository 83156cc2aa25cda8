"""Candidates scored against one recorded target, what depends on the target computed once.

The same numbers as orchestrator.matching.residual.residual_vector, metrics.cost_of
and metrics.smm_epsilon (which share their parts with this module): the target's
weighted columns, the factors sqrt(W_c q_n), the channel index of every residual
element and the target's epsilon scales max_t |x~_i| are kept per target, so a
candidate costs only its own error, J and epsilon (tests/matching/test_scoring.py
checks bit-for-bit equality). Pure computation.
"""

import numpy as np

from .metrics import cost_of, epsilon_from_scales, epsilon_scales
from .residual import residual_channels, residual_from_roots, residual_roots, weighted_channels


class TargetScorer:
    """Scores state arrays (n, 11) on the target's grid.

    previous: a scorer whose sample times and weights may be the same (a target flown
    again under other conditions); its factors are then reused.
    """

    def __init__(self, times: np.ndarray, target_states: np.ndarray, weights,
                 previous: "TargetScorer | None" = None):
        self.times, self.target, self.weights = times, target_states, tuple(weights)
        self.channels = weighted_channels(weights)
        self.weighted = np.asarray(weights) > 0
        self.roots: np.ndarray
        self.residual_channels: np.ndarray
        self.bins: np.ndarray
        if previous is not None and previous.weights == self.weights and np.array_equal(previous.times, times):
            self.roots, self.residual_channels, self.bins = previous.roots, previous.residual_channels, previous.bins
        else:
            self.roots = residual_roots(times, weights)
            self.residual_channels = residual_channels(len(times), weights).astype(np.int16)
            self.residual_channels.setflags(write=False)     # shared by every Evaluation
            self.bins = self.residual_channels.astype(np.int64)
        self.target_weighted = np.asarray(target_states, dtype=float)[:, self.channels]
        self.scales = epsilon_scales(target_states)
        self.target_by_channel = np.ascontiguousarray(np.asarray(target_states, dtype=float).T)

    def serves(self, target_states: np.ndarray, weights) -> bool:
        """True when this scorer was made for this target array and these weights."""
        return self.target is target_states and self.weights == tuple(weights)

    def score(self, states: np.ndarray) -> tuple[np.ndarray, float, np.ndarray, float, np.ndarray]:
        """(r, J, J per channel, epsilon, epsilon per channel) of the candidate's states."""
        states = np.asarray(states, dtype=float)
        residual = residual_from_roots(self.roots, self.target_weighted, states[:, self.channels])
        j, j_channels = cost_of(residual, self.residual_channels, self.bins)
        difference = np.abs(states.T - self.target_by_channel).max(axis=1)   # channel-major: faster
        epsilon, epsilon_channels = epsilon_from_scales(self.scales, difference, self.weighted)
        return residual, j, j_channels, epsilon, epsilon_channels
