"""Output sensitivities of the candidate's trajectory to its free parameters.

Central differences in the scaled parameters z (each bound range = 1,
orchestrator.matching.design_space):

    S_c(t, i) = [y_c(t; z + h e_i) - y_c(t; z - h e_i)] / (2 h)

in the channel's SI unit per bound range of parameter i; the error is O(h^2).
The perturbed designs may lie up to h outside the bounds (the model accepts
them; only the sensitivity is wanted there). Cost: exactly 2 n trajectories,
plus the centre unless the caller passes the centre's own trajectory (the
optimum's, already flown). S and the residual come from each evaluation's
residual vector r (orchestrator.matching.residual: y - y~ = r / sqrt(W q));
every flown trajectory is kept (all 11 states) for the outputs.
"""

from dataclasses import dataclass, field

import numpy as np

from rv6dof.frames import STATE_NAMES

from ..errors import RunError
from .design_space import DesignSpace
from .evaluation import Evaluation, Evaluator
from .jacobian import difference_points, slope
from .residual import channel_errors

CENTRAL_STEP = 1e-3
"""h in scaled parameters: truncation O(h^2) ~ 1e-6 of the curvature, far above the
integration's round-off (~1e-13 of a channel's range): docs/method.md, "Identifiability"."""


@dataclass(frozen=True)
class Sensitivity:
    """S (n_times, n_channels, n_free) of the weighted channels, and what it came from."""

    free: tuple[str, ...]
    channels: tuple[str, ...]           # the weighted channels, STATE_NAMES order
    step: float                         # h (scaled)
    times: np.ndarray
    residual: np.ndarray                # (n_times, n_channels): candidate - target at the centre
    S: np.ndarray                       # (n_times, n_channels, n_free), SI per bound range
    centre: Evaluation
    plus: tuple[Evaluation, ...]        # at z + h e_i
    minus: tuple[Evaluation, ...]       # at z - h e_i
    trajectories: dict = field(default_factory=dict)    # label -> (n_times, 11) states
    flown: int = 0                      # trajectories flown for this sensitivity


def perturbed_points(z: np.ndarray, step: float) -> list[tuple[str, int, np.ndarray]]:
    """(sign, i, z +- h e_i) for each free parameter i: the 2 n points of central differences
    (orchestrator.matching.jacobian)."""
    return [(sign, i, point) for i, pair in enumerate(difference_points(z, step, "central"))
            for sign, point in zip("+-", pair, strict=True)]


def channel_indices(weights) -> list[int]:
    return [k for k, w in enumerate(weights) if w > 0]


def sensitivity_at(evaluator: Evaluator, space: DesignSpace, z, *, step: float = CENTRAL_STEP,
                   centre: tuple[Evaluation, np.ndarray] | None = None) -> Sensitivity:
    """Fly the 2 n perturbed designs (and the centre unless given) and difference them.

    centre: (evaluation, (n_times, 11) states) of the design at z, when already flown.
    """
    z = np.asarray(z, dtype=float)
    flown = 0
    if centre is None:
        evaluation, trajectory = evaluator.evaluate_flown(space.to_design(z))
        flown += 1
        if not evaluation.ok or trajectory is None:
            raise RunError(f"sensitivity: the design at the centre failed: {evaluation.message}")
        centre = (evaluation, trajectory.values)
    centre_eval, centre_values = centre
    trajectories = {"centre": np.asarray(centre_values)}
    results: dict[tuple[str, int], tuple[Evaluation, np.ndarray]] = {}
    points = {}
    for sign, i, point in perturbed_points(z, step):
        points[(sign, i)] = point
        evaluation, trajectory = evaluator.evaluate_flown(space.to_design(point))
        flown += 1
        label = f"{space.free[i]}{sign}"
        if not evaluation.ok or trajectory is None:
            raise RunError(f"sensitivity: the design {label}h failed: {evaluation.message}")
        results[(sign, i)] = (evaluation, trajectory.values)
        trajectories[label] = trajectory.values
    n = len(z)
    weights = evaluator.scenario.objective.weights
    channels = channel_indices(weights)
    times = evaluator.target.times

    def errors(evaluation: Evaluation) -> np.ndarray:
        """x - x~ on the weighted channels, from the evaluation's residual (the one spine)."""
        return channel_errors(np.asarray(evaluation.residual), times, weights)

    S = np.stack([slope(points[("+", i)], errors(results[("+", i)][0]), points[("-", i)], errors(results[("-", i)][0]))
                  for i in range(n)], axis=-1)
    residual = errors(centre_eval)
    return Sensitivity(space.free, tuple(STATE_NAMES[k] for k in channels), step,
                       np.asarray(evaluator.target.times), residual, S, centre_eval,
                       tuple(results[("+", i)][0] for i in range(n)),
                       tuple(results[("-", i)][0] for i in range(n)), trajectories, flown)
