"""The stacked Evaluation of a design over experiments (orchestrator.matching.experiments.stack):
J and its channels weighted sums, epsilon the largest experiment's own epsilon (of its weighted
channels), not the largest of every channel (a defect: simulate's epsilon on the short form
differed from optimize's, 2.89 against 2.32, where an unweighted channel was off most)."""

import numpy as np
import pytest

from orchestrator.config.experiments import MatchExperiment
from orchestrator.matching.evaluation import Evaluation
from orchestrator.matching.experiments import stack


def _evaluation(J, epsilon, epsilon_channels):
    channels = tuple(float(v) for v in epsilon_channels)
    return Evaluation({"m": 10.0}, True, J, (J,) + (0.0,) * 10, epsilon, channels, "",
                      np.array([np.sqrt(J)]), np.array([0]))


def _experiment(name, weight):
    return MatchExperiment(name, None, {}, "target", weight)


def test_epsilon_is_the_largest_experiments_own():
    one = _evaluation(4.0, 0.3, [0.3, 5.0] + [0.0] * 9)      # channel 1 unweighted and far off
    two = _evaluation(9.0, 0.7, [0.7, 0.1] + [0.0] * 9)
    total = stack({"m": 10.0}, [(_experiment("a", 1.0), one), (_experiment("b", 2.0), two)])
    assert total.epsilon == 0.7
    assert total.epsilon_channels[:2] == (0.7, 5.0)
    assert total.J == pytest.approx(4.0 + 2 * 9.0, rel=1e-15)
    assert np.allclose(total.residual, [2.0, np.sqrt(2.0) * 3.0], rtol=1e-15)


def test_the_short_forms_failure_names_no_experiment():
    failed = Evaluation.failed({"m": 10.0}, "candidate: stopped at t = 0.02 s")
    assert stack({"m": 10.0}, [(_experiment("experiment", 1.0), failed)]).message == "candidate: stopped at t = 0.02 s"
    assert stack({"m": 10.0}, [(_experiment("flight", 1.0), failed)]).message == \
        "experiment flight: candidate: stopped at t = 0.02 s"
