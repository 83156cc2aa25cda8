"""Noise estimated from the fit: the output-error relaxation (docs/matching.md, "Estimated noise").

With the noise covariance R unknown, the likelihood is maximised by alternating a fit with R
fixed and R = (1/N) sum_k v_k v_k^T from its residuals v (diagonal: one sigma per channel), each
step lowering the negative log-likelihood, until the sigmas stop changing (Maine and Iliff,
NASA RP-1168, 1986, section 5; Klein and Morelli, Aircraft System Identification, AIAA 2006,
ch. 6). Here each channel of a file reference whose sigma is `estimate` gets its sigma so; the
stated ones keep theirs. Pure functions of the scenario and the fitted samples.
"""

import dataclasses

import numpy as np

from ..config.experiments import FileReference
from ..config.scenario import Scenario

TOLERANCE = 1e-3
"""The relaxation ends when no estimated sigma changes by more than this fraction."""
MAX_PASSES = 10


def estimating(scenario: Scenario) -> bool:
    return any(isinstance(e.reference, FileReference) and any(c.estimated for c in e.reference.channels)
               for e in scenario.experiments)


def residual_sigmas(reference: FileReference, samples: np.ndarray) -> tuple[float, ...]:
    """Each channel's sigma: the RMS of fitted - measured over its used samples (SI) where it is
    estimated, else the stated one."""
    mask = reference.mask()
    return tuple(float(np.sqrt(np.mean((samples[mask[:, j], j] - reference.values[mask[:, j], j]) ** 2)))
                 if c.estimated else c.sigma for j, c in enumerate(reference.channels))


def with_sigmas(scenario: Scenario, sigmas: dict) -> Scenario:
    """The scenario with each named file reference's channel sigmas replaced (experiment -> tuple)."""
    experiments = []
    for e in scenario.experiments:
        if e.name in sigmas and isinstance(e.reference, FileReference):
            channels = tuple(dataclasses.replace(c, sigma=s) for c, s in zip(e.reference.channels, sigmas[e.name],
                                                                            strict=True))
            e = dataclasses.replace(e, reference=dataclasses.replace(e.reference, channels=channels))
        experiments.append(e)
    return dataclasses.replace(scenario, experiments=tuple(experiments))


def largest_change(old: dict, new: dict) -> float:
    """The largest relative change of any sigma between two passes."""
    return max((abs(b / a - 1.0) for name in new for a, b in zip(old[name], new[name], strict=True)), default=0.0)
