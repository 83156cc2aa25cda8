"""Each experiment's whitening B_e at a fit: the factor per residual element that makes it
r / sigma, and the sigma used per channel (stated, a file's, or estimated from the residual).
Pure: a function of the scenario and one evaluation.
"""

import numpy as np

from rv6dof.frames import STATE_NAMES

from ..config.experiments import FileReference
from ..config.scenario import Scenario
from ..matching.evaluation import Evaluation
from ..matching.information import noise_estimate
from ..matching.residual import residual_roots, weighted_channels


def whitening(scenario: Scenario, name: str, evaluation: Evaluation) -> tuple[np.ndarray, dict]:
    """B_e (per residual element) and the sigma used per channel."""
    experiment = scenario.experiment_named(name)
    r, channels = evaluation.residual, evaluation.residual_channels
    assert r is not None and channels is not None
    if isinstance(experiment.reference, FileReference):
        return np.ones(len(r)), {c.output: (c.sigma, "estimated" if c.estimated else "file")
                                 for c in experiment.reference.channels}
    weights = np.asarray(scenario.objective.weights, dtype=float)
    used = weighted_channels(weights)
    grid = np.arange(len(r) // len(used)) * scenario.experiment.step     # the master grid (fmi.master)
    root = residual_roots(grid, weights).ravel()       # the factors the residual carries
    error = r / root
    stated = scenario.objective.weighting.noise
    sigma, noise = np.zeros(len(r)), {}
    for k in used:
        value = stated[k] if stated is not None and stated[k] is not None else None
        source = "stated" if value is not None else "estimated"
        if value is None:
            value = noise_estimate(error[channels == k])
        noise[STATE_NAMES[k]] = (float(value), source)
        sigma[channels == k] = value
    with np.errstate(divide="ignore"):
        return np.where(sigma > 0, 1.0 / (root * sigma), 0.0), noise
