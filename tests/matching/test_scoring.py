"""TargetScorer gives the numbers of the per-case formulas, bit for bit.

The reference below is the scoring as written before the scorer existed (residual
sqrt(W_c q_n) (x_c - x~_c) time-major, J = r . r, J_c by bincount, SMM epsilon
from max_t |x~_i|): the scorer, the shared functions and the Evaluator must all
give exactly its doubles.
"""

import numpy as np
import pytest

from orchestrator.matching.metrics import cost_of, smm_epsilon, tracking_error
from orchestrator.matching.residual import residual_channels, residual_vector
from orchestrator.matching.scoring import TargetScorer

WEIGHTS = (0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 2.5, 0.0, 1e-3, 4.0, 0.5)


def reference_score(times, target, candidate, weights):
    channels = np.flatnonzero(np.asarray(weights, dtype=float) > 0)
    q = np.zeros(len(times))
    dt = np.diff(times)
    q[:-1] += dt / 2
    q[1:] += dt / 2
    root = np.sqrt(np.outer(q, np.asarray(weights, dtype=float)[channels]))
    r = (root * (candidate[:, channels] - target[:, channels])).ravel()
    index = np.tile(channels, len(times)).astype(np.int16)
    squares = r ** 2
    j_channels = np.bincount(index.astype(np.int64), squares, minlength=11)[:11]
    scale = np.max(np.abs(target), axis=0)
    difference = np.max(np.abs(candidate - target), axis=0)
    with np.errstate(divide="ignore", invalid="ignore"):
        eps = np.where(scale > 0, difference / np.where(scale > 0, scale, 1.0),
                       np.where(difference > 0, np.inf, 0.0))
    return r, float(squares.sum()), j_channels, float(eps[np.asarray(weights) > 0].max()), eps, index


def flights(seed: int, n: int = 1561):
    rng = np.random.default_rng(seed)
    times = np.arange(n) * 0.01
    target = rng.normal(size=(n, 11)) * np.logspace(-3, 4, 11)
    target[:, 7] = 0.0                                    # a channel identically zero in the target
    candidate = target + rng.normal(size=(n, 11)) * 1e-2 * np.abs(target).max(axis=0)
    candidate[:, 7] = 0.0
    return times, target, candidate


def same(a, b) -> bool:
    return np.asarray(a).shape == np.asarray(b).shape and np.asarray(a).tobytes() == np.asarray(b).tobytes()


@pytest.mark.parametrize("seed", range(5))
def test_scorer_and_functions_equal_the_reference_bit_for_bit(seed):
    times, target, candidate = flights(seed)
    r, j, j_channels, eps, eps_channels, index = reference_score(times, target, candidate, WEIGHTS)
    scorer = TargetScorer(times, target, WEIGHTS)
    for got in (scorer.score(candidate), scorer.score(candidate.copy(order="F"))):
        assert same(got[0], r) and got[1] == j and same(got[2], j_channels)
        assert got[3] == eps and same(got[4], eps_channels)
    assert same(scorer.residual_channels, index)
    assert same(residual_vector(times, target, candidate, WEIGHTS), r)
    assert same(residual_channels(len(times), WEIGHTS).astype(np.int16), index)
    assert cost_of(r, index)[0] == j and same(cost_of(r, index)[1], j_channels)
    assert tracking_error(times, target, candidate, WEIGHTS)[0] == j
    assert smm_epsilon(target, candidate, WEIGHTS)[0] == eps and same(smm_epsilon(target, candidate, WEIGHTS)[1],
                                                                      eps_channels)


def test_a_scorer_for_a_new_target_on_the_same_grid_reuses_the_factors_and_stays_exact():
    times, target, candidate = flights(7)
    first = TargetScorer(times, target, WEIGHTS)
    _t, other_target, other_candidate = flights(8)
    second = TargetScorer(times, other_target, WEIGHTS, first)
    assert second.roots is first.roots and second.serves(other_target, WEIGHTS) and not second.serves(target, WEIGHTS)
    r, j, _jc, eps, eps_channels, _i = reference_score(times, other_target, other_candidate, WEIGHTS)
    got = second.score(other_candidate)
    assert same(got[0], r) and got[1] == j and got[3] == eps and same(got[4], eps_channels)
    shorter = TargetScorer(times[:-5], other_target[:-5], WEIGHTS, first)     # another grid: its own factors
    assert shorter.roots is not first.roots and shorter.score(other_candidate[:-5])[1] == \
        reference_score(times[:-5], other_target[:-5], other_candidate[:-5], WEIGHTS)[1]


def test_the_shared_channel_index_cannot_be_changed_by_one_evaluation():
    times, target, _candidate = flights(1, 50)
    with pytest.raises(ValueError):
        TargetScorer(times, target, WEIGHTS).residual_channels[0] = 3
