"""Channel weighting of the tracking error: the method's raw W, normalised W, output error.

The method's J = sum_i J_i, J_i = W_i integral e_i^2 dt (docs/method.md,
"Tracking error J"). A weighting multiplies each channel's part by a factor,

    cost = sum_i f_i J_i

    none          f_i = 1 (the method's J, bit for bit: cost is J itself)
    target_rms    f_i = 1 / rms_t(x~_i)^2            (W_i / scale_i^2)
    target_range  f_i = 1 / (max_t x~_i - min_t x~_i)^2
    output_error  f_i = 1 / (W_i R_i), R_i = the residual mean square of channel i,
                  re-estimated after each optimisation (docs/method.md, "Channel weighting"):
                  cost = sum_{W_i > 0} integral e_i^2 / R_i dt, the output-error (maximum-
                  likelihood) cost of aircraft system identification with R = diag(R_i)
                  (Maine & Iliff, NASA RP-1168, Ch. 5: the relaxation that alternates
                  minimising over the parameters and re-estimating R).

Pure computation: no FMU, no engine. The factors come from J_channels (which
carry W), so the evaluations and the engines are the same for every weighting.
"""

from dataclasses import dataclass
from typing import Any

import numpy as np

from rv6dof.frames import STATE_NAMES

from ..config.weighting import Weighting
from ..errors import RunError
from .evaluation import Evaluation

R_FLOOR = 1e-12
"""R_i is kept >= R_FLOOR x the target channel's mean square (a channel matched exactly
would otherwise get an infinite weight)."""


def weighted_cost(evaluation: Evaluation, factors) -> float:
    """sum_i f_i J_i; the evaluation's own J when factors is None (the method's J exactly)."""
    if factors is None:
        return evaluation.J
    return float(np.dot(np.asarray(evaluation.J_channels, dtype=float), factors))


def channel_scales(normalise: str, target_states: np.ndarray) -> np.ndarray:
    """Per channel scale of the recorded target (SI units of the channel)."""
    x = np.asarray(target_states, dtype=float)
    if normalise == "target_rms":
        return np.sqrt(np.mean(x**2, axis=0))
    if normalise == "target_range":
        return x.max(axis=0) - x.min(axis=0)
    raise ValueError(f"normalise {normalise!r}")


def normalise_factors(normalise: str, weights, target_states: np.ndarray) -> np.ndarray | None:
    """f_i = 1 / scale_i^2 on weighted channels (None for `none`); RunError on a zero scale."""
    if normalise == "none":
        return None
    scales = channel_scales(normalise, target_states)
    weighted = np.asarray(weights, dtype=float) > 0
    zero = [n for n, s, w in zip(STATE_NAMES, scales, weighted, strict=True) if w and not s > 0]
    if zero:
        raise RunError(f"objective.normalise: {normalise}: the target's {', '.join(zero)} "
                       f"{'is' if len(zero) == 1 else 'are'} constant (scale 0): give "
                       f"{'it' if len(zero) == 1 else 'them'} weight 0 or use normalise: none")
    return np.where(weighted, 1.0 / np.where(weighted, scales, 1.0) ** 2, 0.0)


def residual_mean_squares(J_channels, weights, duration: float, target_states=None) -> np.ndarray:
    """R_i = J_i / (W_i T), the time-mean square residual of each weighted channel (0 elsewhere)."""
    w = np.asarray(weights, dtype=float)
    j = np.asarray(J_channels, dtype=float)
    R = np.where(w > 0, j / np.where(w > 0, w, 1.0) / duration, 0.0)
    if target_states is not None:
        floor = R_FLOOR * np.mean(np.asarray(target_states, dtype=float) ** 2, axis=0)
        R = np.where(w > 0, np.maximum(R, floor), 0.0)
    return R


def output_error_factors(R: np.ndarray, weights) -> np.ndarray:
    """f_i = 1 / (W_i R_i) on weighted channels: cost = sum integral e_i^2 / R_i dt."""
    w = np.asarray(weights, dtype=float)
    ok = (w > 0) & (R > 0)
    return np.where(ok, 1.0 / np.where(ok, w * R, 1.0), 0.0)


@dataclass(frozen=True)
class Pass:
    """One output-error pass: the R it minimised with, the optimum, R re-estimated there."""

    number: int
    R: tuple
    result: Any             # OptimizationResult (orchestrator.matching.optimize)
    R_next: tuple
    change: float           # max_i |R_next_i / R_i - 1| over weighted channels


def relative_change(R_new: np.ndarray, R_old: np.ndarray) -> float:
    ok = R_old > 0
    return float(np.max(np.abs(R_new[ok] / R_old[ok] - 1.0))) if np.any(ok) else 0.0


def output_error_passes(run_pass, J_channels_start, weights, duration: float, target_states,
                        tolerance: float, max_passes: int) -> tuple[list[Pass], bool]:
    """Alternate: minimise with R fixed (run_pass(factors, k) -> (result, J_channels at its
    optimum)), re-estimate R there; stop when R changes by < tolerance (relative, every
    weighted channel) or after max_passes. Returns (passes, converged)."""
    R = residual_mean_squares(J_channels_start, weights, duration, target_states)
    passes: list[Pass] = []
    for k in range(max_passes):
        result, J_channels = run_pass(output_error_factors(R, weights), k)
        R_next = residual_mean_squares(J_channels, weights, duration, target_states)
        change = relative_change(R_next, R)
        passes.append(Pass(k + 1, tuple(R), result, tuple(R_next), change))
        R = R_next
        if change < tolerance or getattr(result, "status", "") == "interrupted":
            return passes, change < tolerance
    return passes, False


def describe(weighting: Weighting) -> str:
    """One line naming the weighting, for reports."""
    if weighting.cost == "output_error":
        return (f"output error (R re-estimated between passes, tolerance {weighting.tolerance:g}, "
                f"at most {weighting.max_passes} passes)")
    return "the method's raw W" if weighting.normalise == "none" else f"W_i / scale_i^2, scale = {weighting.normalise}"
