"""The method's step 2: SLSQP on scaled parameters and a scaled J.

f(z) = J(design(z)) / J_start, z in [0, 1]^n (orchestrator.matching.design_space).
With channel factors (orchestrator.matching.weighting), J is replaced by the
weighted cost sum_i factor_i J_i; without them it is the method's J exactly.
Gradients by forward differences (backward at an upper bound) with a step
well above the integration's round-off noise; the perturbed evaluations of one
gradient go to the engine together, so a pool runs them in parallel. A design
the FMU rejects scores `penalty` (a large finite value). A stop request
(`should_stop()` true, checked before each batch of evaluations) returns the
best feasible point found so far with status "interrupted". A run in which no
evaluation succeeded has status "failed" and the first failure's reason.
"""

import time
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import minimize

from .design_space import DesignSpace
from .evaluation import Evaluation
from .weighting import weighted_cost


@dataclass(frozen=True)
class IterationRecord:
    start: str
    iteration: int
    J: float
    design: dict
    evaluations: int
    elapsed_s: float


@dataclass
class LocalOptimum:
    start: str
    start_design: dict
    design: dict
    J: float
    J_start: float
    status: str
    message: str
    iterations: int
    evaluations: int
    active: list = field(default_factory=list)
    cost: float = float("nan")      # the minimised cost at `design` (J itself without channel factors)
    J_channels: tuple = ()          # J per channel at `design` (raw W)


@dataclass
class OptimizationResult:
    status: str
    message: str
    best: LocalOptimum
    local_optima: list
    history: list
    evaluations: int
    wall_time_s: float


class StopRequested(Exception):
    """Raised inside the objective when a stop was requested; ends one SLSQP run."""


def never_stop() -> bool:
    return False


class _Objective:
    """Scaled cost with a cache, an evaluation count, the best feasible point seen
    and the first failure's reason."""

    def __init__(self, space: DesignSpace, engine, penalty: float, fd_step: float, should_stop=never_stop,
                 factors=None):
        self.space, self.engine, self.penalty, self.fd_step = space, engine, penalty, fd_step
        self.should_stop = should_stop
        self.factors = factors
        self.cache: dict[bytes, Evaluation] = {}
        self.scale = 1.0
        self.count = 0
        self.best: tuple[float, np.ndarray, Evaluation] | None = None
        self.first_failure = ""

    def _evaluate(self, points: list[np.ndarray], *, stoppable: bool = True) -> list[Evaluation]:
        missing = [z for z in points if z.tobytes() not in self.cache]
        if missing:
            if stoppable and self.should_stop():
                raise StopRequested
            evaluations = self.engine.map([self.space.to_design(z) for z in missing])
            for z, evaluation in zip(missing, evaluations, strict=True):
                self.cache[z.tobytes()] = evaluation
                self.count += 1
                if not evaluation.ok and not self.first_failure:
                    self.first_failure = evaluation.message
                if evaluation.ok and self.space.feasible(z, 1e-7) and (
                        self.best is None or self.cost(evaluation) < self.best[0]):
                    self.best = (self.cost(evaluation), z.copy(), evaluation)
        return [self.cache[z.tobytes()] for z in points]

    def cost(self, evaluation: Evaluation) -> float:
        return weighted_cost(evaluation, self.factors)

    def scaled(self, evaluation: Evaluation) -> float:
        return self.cost(evaluation) / self.scale if evaluation.ok else self.penalty

    def value(self, z) -> float:
        return self.scaled(self._evaluate([np.asarray(z, dtype=float)])[0])

    def gradient(self, z) -> np.ndarray:
        z = np.asarray(z, dtype=float)
        steps = np.where(z + self.fd_step <= 1.0, self.fd_step, -self.fd_step)
        points = [z] + [z + steps[i] * np.eye(len(z))[i] for i in range(len(z))]
        values = [self.scaled(e) for e in self._evaluate(points)]
        return (np.array(values[1:]) - values[0]) / steps


def minimise_from(label: str, z0: np.ndarray, space: DesignSpace, engine, *, penalty: float,
                  ftol: float, max_iterations: int, fd_step: float, history: list,
                  on_iteration=None, started: float | None = None, should_stop=never_stop,
                  factors=None) -> LocalOptimum:
    """One SLSQP run from scaled start z0; appends IterationRecords to `history`.

    The start is always evaluated, so even a run stopped at once has a best point.
    """
    started = time.perf_counter() if started is None else started
    objective = _Objective(space, engine, penalty, fd_step, should_stop, factors)
    start_eval = objective._evaluate([np.asarray(z0, dtype=float)], stoppable=False)[0]
    if start_eval.ok and objective.cost(start_eval) > 0:
        objective.scale = objective.cost(start_eval)
    iterations = [0]

    def record(z):
        evaluation = objective._evaluate([np.asarray(z, dtype=float)], stoppable=False)[0]
        entry = IterationRecord(label, iterations[0], evaluation.J, space.to_design(z),
                                objective.count, time.perf_counter() - started)
        history.append(entry)
        if on_iteration:
            on_iteration(entry)
        iterations[0] += 1

    record(z0)
    constraints = [{"type": "ineq", "fun": (lambda z, a=a, b=b: a @ z - b), "jac": (lambda z, a=a: a)}
                   for _name, a, b in space.linear_rows()]
    status, message = "failed", ""
    try:
        result = minimize(objective.value, np.asarray(z0, dtype=float), jac=objective.gradient,
                          method="SLSQP", bounds=[(0.0, 1.0)] * len(z0), constraints=constraints,
                          callback=record, options={"maxiter": max_iterations, "ftol": ftol})
        message = str(result.message)
        status = "converged" if result.success else ("max_iterations" if result.status == 9 else "failed")
    except StopRequested:
        status, message = "interrupted", "interrupted (stop signal); best point so far"
    if objective.best is None:
        best_z, best_eval = np.asarray(z0, dtype=float), start_eval
        if status != "interrupted":
            status, message = "failed", f"no candidate could be scored; the first failure: " \
                                        f"{objective.first_failure or 'infeasible start'}"
    else:
        _, best_z, best_eval = objective.best
    return LocalOptimum(label, space.to_design(z0), space.to_design(best_z), best_eval.J,
                        start_eval.J, status, message, max(iterations[0] - 1, 0), objective.count,
                        space.active(best_z), objective.cost(best_eval), tuple(best_eval.J_channels))


def optimise(space: DesignSpace, engine, starts: list[tuple[str, dict]], *, penalty: float,
             ftol: float, max_iterations: int, fd_step: float, on_iteration=None,
             should_stop=never_stop, factors=None) -> OptimizationResult:
    """SLSQP from each start in turn; the best local optimum wins. Stops early when
    `should_stop()` turns true."""
    started = time.perf_counter()
    history: list[IterationRecord] = []
    optima: list[LocalOptimum] = []
    for label, design in starts:
        optimum = minimise_from(label, space.to_scaled(design), space, engine, penalty=penalty,
                                ftol=ftol, max_iterations=max_iterations, fd_step=fd_step,
                                history=history, on_iteration=on_iteration, started=started,
                                should_stop=should_stop, factors=factors)
        optima.append(optimum)
        if optimum.status == "interrupted":
            break
    finite = [o for o in optima if np.isfinite(o.cost)]
    best = min(finite, key=lambda o: o.cost) if finite else optima[0]
    status, message = best.status, best.message
    if optima[-1].status == "interrupted":
        status, message = "interrupted", optima[-1].message
    return OptimizationResult(status, message, best, optima, history,
                              sum(o.evaluations for o in optima), time.perf_counter() - started)
