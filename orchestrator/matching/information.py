"""What the data determine: the Fisher information, the Cramer-Rao bounds, the correlations and
the noise estimate, one definition each for identify, optimize's identifiability report and the
fits' bounds (docs/method.md, "Identifiability"; docs/matching.md).

With A the Jacobian of the whitened residual (y - y~) / sigma with respect to the scaled
parameters z (each bound range = 1; orchestrator.matching.jacobian), for independent Gaussian
noise sigma per sample and channel:

    Fisher information   F = A^T A
    Cramer-Rao bound     sd(z_i) >= sqrt((F^-1)_ii);  in SI: x span_i
    correlation          C_ij = (F^-1)_ij / sqrt((F^-1)_ii (F^-1)_jj)
    noise estimate       sigma_c = RMS of the channel's residual y - y~ where no sigma is stated

F^-1 is the pseudo-inverse (eigen-decomposition; directions below 1e-15 of the largest
eigenvalue are undetermined: their bound is then that of the rest, not infinite; a parameter no
datum sees has an all-zero column and an infinite bound). References: Maine & Iliff, NASA
RP-1168 (1986), Ch. 4-5; Jategaonkar, Flight Vehicle System Identification (AIAA 2006), Ch. 4.
Pure computation.
"""

import math
from dataclasses import dataclass

import numpy as np

PSEUDO_INVERSE_RCOND = 1e-15
"""Relative eigenvalue below which F's direction counts as undetermined (about 5 double epsilons)."""


def fisher_information(whitened_jacobian: np.ndarray) -> np.ndarray:
    """F = A^T A, A (n_residuals, n_parameters) the Jacobian of the whitened residual."""
    A = np.asarray(whitened_jacobian, dtype=float)
    return A.T @ A


@dataclass(frozen=True)
class Bounds:
    covariance: np.ndarray      # F^-1 (scaled parameters)
    scaled: np.ndarray          # sqrt(diag F^-1): the bound per bound range; inf for an unseen parameter
    correlation: np.ndarray

    def si(self, span) -> np.ndarray:
        """The bounds in SI: scaled x each parameter's bound range."""
        return self.scaled * np.asarray(span, dtype=float)


def cramer_rao(fisher: np.ndarray) -> Bounds:
    """The Cramer-Rao bounds and correlations of F (module docstring)."""
    F = np.asarray(fisher, dtype=float)
    covariance = np.linalg.pinv(F, rcond=PSEUDO_INVERSE_RCOND, hermitian=True)
    scaled = np.sqrt(np.abs(np.diag(covariance)))
    with np.errstate(divide="ignore", invalid="ignore"):
        correlation = covariance / np.outer(scaled, scaled)
    unseen = np.all(F == 0, axis=0)
    return Bounds(covariance, np.where(unseen, math.inf, scaled), correlation)


def noise_estimate(errors) -> float:
    """sigma of a channel from its residuals y - y~ (any shape): their RMS (the output-error
    method's estimate at the fit, Maine & Iliff Ch. 5)."""
    errors = np.asarray(errors, dtype=float)
    return float(np.sqrt(np.mean(errors ** 2)))


def d_criterion(fisher: np.ndarray) -> float:
    """log det F, the D-optimal criterion (the confidence ellipsoid's volume shrinks as it grows:
    Goodwin & Payne, Dynamic System Identification, 1977, Ch. 6); a direction below
    PSEUDO_INVERSE_RCOND of the largest eigenvalue counts at that floor, so an experiment that
    leaves a parameter undetermined ranks low but finite. -inf for F = 0."""
    values = np.linalg.eigvalsh(np.asarray(fisher, dtype=float))
    floor = max(float(values[-1]), 0.0) * PSEUDO_INVERSE_RCOND if len(values) else 0.0
    if floor == 0.0:
        return -math.inf
    return float(np.sum(np.log(np.maximum(values, floor))))
