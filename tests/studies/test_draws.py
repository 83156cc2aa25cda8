"""The variates computed together are numpy's own draws, bit for bit: the first U(-1, 1) or
N(0, 1) of default_rng(SeedSequence(seed, spawn_key=(i, p)))."""

import numpy as np
import pytest

from orchestrator.config.scenario import load_scenario
from orchestrator.studies.draws import first_draws
from orchestrator.studies.sampling import variates, variates_of
from tests.conftest import EXAMPLE


def numpy_draw(seed: int, index: int, position: int, normal: bool) -> float:
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(index, position)))
    return rng.standard_normal() if normal else rng.uniform(-1.0, 1.0)


@pytest.mark.parametrize("seed", [0, 1, 7, 123_456, 2**31, 2**32 - 1, 2**32, 2**40 + 3])
def test_first_draws_are_numpys_draws(seed):
    indices = [0, 1, 2, 5, 99, 99_999, 2**32 - 1, 2**32 + 5]
    positions = [0, 1, 3, 13, 40]
    normal = [True, False, True, False, False]
    got = first_draws(seed, indices, positions, normal)
    expected = [[numpy_draw(seed, i, p, n) for p, n in zip(positions, normal, strict=True)] for i in indices]
    assert got.tobytes() == np.array(expected).tobytes()


def test_the_monte_carlos_variates_are_the_definitions_draws():
    robustness = load_scenario(EXAMPLE).robustness_section()
    rows = variates_of(robustness, range(300), 11)
    for i in (0, 1, 150, 299):
        expected = [numpy_draw(11, i, d.position, d.distribution != "uniform") for d in robustness.dispersions]
        assert rows[i].tobytes() == np.array(expected).tobytes() == variates(robustness, i, 11).tobytes()
    assert variates_of(robustness, [], 11).shape == (0, len(robustness.dispersions))
