"""Robust design: minimise the mean (+ k std) of the cost over N dispersed cases.

The cases are the Monte Carlo samples of `trajmatch robustness` (the scenario's
`robustness:` block; orchestrator.studies.sampling) drawn around each design
the optimiser asks for, with common random numbers: sample i always has the
variates of (seed, i), whatever the design and the iteration, so the sample
mean is a smooth function of the design and finite differences see the design's
effect only. A design's dispersed mass properties follow it (relative spreads
scale with it); the shared conditions (entry state, density, aero scales) are
the same for every design.

RobustObjective is engine-shaped (map(designs) -> Evaluations), so the solvers
of orchestrator.matching.optimize run on it unchanged: the n + 1 designs of a
gradient become (n + 1) x N cases sent to the engine (pool or Dask) together.
With k = 0 the aggregate carries the residual of the mean cost (mean_residual),
so the solver has its Jacobian and convergence test. Over an ExperimentSet
(a scenario with experiments) each case is flown in every experiment. A design
is scored failed (penalty) when any of its samples fails.
"""

import inspect
import math

import numpy as np

from ..config.robustness import Robustness
from ..config.scenario import Scenario
from ..matching.evaluation import Evaluation
from ..matching.residual import with_factors
from ..matching.weighting import weighted_cost
from .sampling import sample, variates_of
from .statistics import probability_under, statistics


def flights_per_case(engine) -> int:
    """Trajectories one case costs: one, or one per experiment (matching.experiments.ExperimentSet)."""
    return getattr(engine, "flights_per_case", 1)


class RobustObjective:
    """Designs in, one aggregate Evaluation per design out: J = mean + k std of the cost."""

    def __init__(self, engine, scenario: Scenario, robustness: Robustness, samples: int, seed: int,
                 k: float = 0.0, factors=None):
        self.engine, self.scenario, self.robustness = engine, scenario, robustness
        self.samples, self.seed, self.k, self.factors = samples, seed, k, factors
        self.indices_used: list[tuple[int, ...]] = []     # sample indices of each map() call
        self.trajectories = 0
        self._variates: dict[int, np.ndarray] = {}         # sample index -> its variates (common to all designs)

    def describe(self) -> str:
        inner = self.engine.describe() if hasattr(self.engine, "describe") else "engine"
        return f"robust objective ({self.samples} samples, seed {self.seed}) on {inner}"

    def cases(self, design: dict, indices=None) -> list:
        """The dispersed Cases of `design`, one per sample index (default all N, in order)."""
        indices = range(self.samples) if indices is None else indices
        new = [i for i in dict.fromkeys(indices) if i not in self._variates]
        self._variates.update(zip(new, variates_of(self.robustness, new, self.seed), strict=True))
        return [sample(self.robustness, self.scenario, design, i, self.seed, self._variates[i]).case
                for i in indices]

    def evaluate_samples(self, designs: list[dict], indices=None) -> list[list[Evaluation]]:
        """Every design's sample evaluations (indices: default all N), all sent to the engine
        together, sample by sample: the designs of one sample share its target flight, so a
        worker that gets them in one batch flies that target once."""
        indices = list(range(self.samples) if indices is None else indices)
        cases = [dict(zip(indices, self.cases(design, indices), strict=True)) for design in designs]
        items = [((d, i), cases[d][i]) for i in indices for d in range(len(designs))]
        self.indices_used.append(tuple(i for (_d, i), _c in items))
        self.trajectories += len(items) * flights_per_case(self.engine)
        if "batch" in inspect.signature(self.engine.stream).parameters:
            results = dict(self.engine.stream(items, batch=len(designs)))
        else:
            results = dict(self.engine.stream(items))
        return [[results[(d, i)].evaluation for i in indices] for d in range(len(designs))]

    def map(self, designs: list[dict]) -> list[Evaluation]:
        return [self.aggregate(design, evaluations)
                for design, evaluations in zip(designs, self.evaluate_samples(designs), strict=True)]

    def aggregate(self, design: dict, evaluations: list[Evaluation]) -> Evaluation:
        failed = [e for e in evaluations if not e.ok]
        if failed:
            return Evaluation.failed(design, f"{len(failed)} of {len(evaluations)} samples failed: "
                                     f"{failed[0].message}")
        costs = np.array([weighted_cost(e, self.factors) for e in evaluations])
        value = float(costs.mean() + self.k * costs.std(ddof=0))
        mean = lambda key: tuple(np.mean([getattr(e, key) for e in evaluations], axis=0))  # noqa: E731
        residual, channels = self.mean_residual(evaluations)
        return Evaluation(dict(design), True, value, mean("J_channels"),
                          float(np.mean([e.epsilon for e in evaluations])), mean("epsilon_channels"),
                          residual=residual, residual_channels=channels)

    def mean_residual(self, evaluations: list[Evaluation]) -> tuple[np.ndarray | None, np.ndarray | None]:
        """With k = 0, the residual of the mean cost: (f r_1, ..., f r_N) / sqrt(N) (each sample's
        residual with the channel factors f applied), whose square is the mean of the samples'
        costs, so the solver has its Jacobian and convergence test (orchestrator.matching.optimize).
        (None, None) with k > 0 (the standard deviation has no residual) or a sample without one."""
        pairs = [(e.residual, e.residual_channels) for e in evaluations]
        if self.k != 0 or any(r is None or c is None for r, c in pairs):
            return None, None
        root = math.sqrt(len(evaluations))
        residual = np.concatenate([with_factors(r, c, self.factors) / root for r, c in pairs])  # type: ignore[arg-type]
        return residual, np.concatenate([c for _r, c in pairs])


def design_statistics(nominal: Evaluation, evaluations: list[Evaluation], tolerance: float,
                      factors=None) -> dict:
    """Nominal J, and over the samples: J statistics (mean, p95, ...) and P(epsilon <= tolerance)."""
    J = np.array([e.J if e.ok else math.nan for e in evaluations])
    cost = np.array([weighted_cost(e, factors) if e.ok else math.nan for e in evaluations])
    eps = np.array([e.epsilon if e.ok else math.nan for e in evaluations])
    return {"design": nominal.design, "J_nominal": nominal.J, "epsilon_nominal": nominal.epsilon,
            "cost_nominal": weighted_cost(nominal, factors),
            "J": statistics(J), "cost": statistics(cost), "epsilon": statistics(eps),
            "P_epsilon_under_tolerance": probability_under(eps, tolerance, len(evaluations)),
            "failed": int(sum(not e.ok for e in evaluations))}


COMPARISON_CASES_PER_WORKER = 4
"""Fresh cases per worker sent at once by compare_designs; a stop request is honoured between
such batches."""


def compare_designs(engine, scenario: Scenario, robustness: Robustness, designs: dict, samples: int,
                    seed: int, factors=None, should_stop=None) -> dict | None:
    """Each named design's nominal score and its statistics over `samples` fresh dispersed
    cases; None when should_stop() turned true before they were all flown."""
    checker = RobustObjective(engine, scenario, robustness, samples, seed, factors=factors)
    names = list(designs)
    nominal = engine.map([designs[n] for n in names])
    spread: list[list[Evaluation]] = [[] for _ in names]
    batch = COMPARISON_CASES_PER_WORKER * max(1, getattr(engine, "workers", 1) or 1)
    for first in range(0, samples, batch):
        if should_stop is not None and should_stop():
            return None
        part = checker.evaluate_samples([designs[n] for n in names], range(first, min(first + batch, samples)))
        for k, evaluations in enumerate(part):
            spread[k] += evaluations
    tolerance = scenario.objective.epsilon_tolerance
    return {"samples": samples, "seed": seed, "epsilon_tolerance": tolerance,
            "trajectories": len(names) * flights_per_case(engine) + checker.trajectories,
            "designs": {n: design_statistics(nominal[k], spread[k], tolerance, factors)
                        for k, n in enumerate(names)}}
