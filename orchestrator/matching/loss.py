"""Robust losses for a file reference's residual in sigma units (docs/matching.md, "Wild points").

With a loss rho and a scale c (in sigma), the cost of residual elements r_k is
sum_k c^2 rho((r_k / c)^2) instead of sum_k r_k^2, the losses of SciPy's
least_squares (Huber, P. J., "Robust Estimation of a Location Parameter", Ann.
Math. Statist. 35, 1964; Klein and Morelli, Aircraft System Identification,
AIAA 2006, ch. 6):

    linear   rho(z) = z
    huber    rho(z) = z (z <= 1),  2 sqrt(z) - 1 (z > 1)
    soft_l1  rho(z) = 2 (sqrt(1 + z) - 1)
    cauchy   rho(z) = ln(1 + z)

Each is z near 0 (an inlier costs what it did) and grows slower for wild points.
The cost is written as the square of a residual, r'_k = sign(r_k) c sqrt(rho(z_k)),
so every solver, the convergence test and the Fisher matrix work on it as on r;
the effective weight of a sample is rho'(z_k) (1 for linear). Its slope dr'/dr =
rho'(z) sqrt(z / rho(z)) (1 at r = 0) carries a finite difference of the plain residual
r, which is as smooth as the model's outputs, to one of r' (the chain rule): differencing
r' itself bends with the loss wherever a step moves a sample across the scale c. Pure numpy.
"""

import numpy as np

from ..config.experiments import Loss


def rho(kind: str, z: np.ndarray) -> np.ndarray:
    z = np.asarray(z, dtype=float)
    if kind == "linear":
        return z
    if kind == "huber":
        return np.where(z <= 1.0, z, 2.0 * np.sqrt(z) - 1.0)
    if kind == "soft_l1":
        return 2.0 * z / (np.sqrt(1.0 + z) + 1.0)     # 2 (sqrt(1 + z) - 1), without the cancellation
    if kind == "cauchy":
        return np.log1p(z)
    raise ValueError(f"loss {kind!r}")


def weights(loss: Loss, residual: np.ndarray) -> np.ndarray:
    """rho'(z_k): each element's effective weight in the loss (1 for an inlier of every loss)."""
    z = (np.asarray(residual, dtype=float) / loss.scale) ** 2
    if loss.kind == "huber":
        return np.where(z <= 1.0, 1.0, 1.0 / np.sqrt(np.maximum(z, 1.0)))
    if loss.kind == "soft_l1":
        return 1.0 / np.sqrt(1.0 + z)
    if loss.kind == "cauchy":
        return 1.0 / (1.0 + z)
    return np.ones_like(z)


def residual_slope(loss: Loss, residual: np.ndarray) -> np.ndarray:
    """dr'/dr of r' = robust_residual(loss, r), elementwise: rho'(z) sqrt(z / rho(z)), z = (r / c)^2
    (1 where z = 0, and for linear)."""
    r = np.asarray(residual, dtype=float)
    if not loss.robust:
        return np.ones_like(r)
    z = (r / loss.scale) ** 2
    value = rho(loss.kind, z)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(value > 0, z / value, 1.0)     # z / rho(z) >= 1, 1 at z = 0
    return weights(loss, r) * np.sqrt(ratio)


def robust_residual(loss: Loss, residual: np.ndarray) -> np.ndarray:
    """r'_k = sign(r_k) c sqrt(rho((r_k / c)^2)): r' . r' is the loss's cost; r itself for linear."""
    r = np.asarray(residual, dtype=float)
    if not loss.robust:
        return r
    c = loss.scale
    return np.sign(r) * c * np.sqrt(rho(loss.kind, (r / c) ** 2))


def plain_residual(loss: Loss, robust: np.ndarray) -> np.ndarray:
    """r back from r' = robust_residual(loss, r) (each loss's rho is increasing, so one r each)."""
    r = np.asarray(robust, dtype=float)
    if not loss.robust:
        return r
    c = loss.scale
    value = (r / c) ** 2                                # rho(z)
    if loss.kind == "huber":
        z = np.where(value <= 1.0, value, ((value + 1.0) / 2.0) ** 2)
    elif loss.kind == "soft_l1":
        z = value + value ** 2 / 4.0                     # (1 + rho / 2)^2 - 1
    else:                                               # cauchy
        z = np.expm1(value)
    return np.sign(r) * c * np.sqrt(z)
