"""The method's step 2: minimise the cost r . r over the design, using the residual's structure.

Scaled parameters z in [0, 1]^n (orchestrator.matching.design_space) and the
scaled cost phi(z) = cost(z) / cost(z_scale). The residual r(z) of each
evaluation (orchestrator.matching.residual; channel factors applied) gives

    Jacobian  J_r by forward differences from n + 1 flights (the centre and one
              step h per parameter, backward at an upper bound), or central
              differences from 2 n + 1 (optimization.jacobian: central);
    gradient  2 J_r^T r;      Gauss-Newton Hessian 2 J_r^T J_r.

The perturbed flights of one Jacobian go to the engine together, so a pool runs
them in parallel. Two solvers:
 - SLSQP (default; the method's SQP), fed that gradient. SLSQP's ftol acts on
   phi in absolute terms, so a run is restarted from its best point with phi
   rescaled by the cost there (a fresh BFGS model, ftol relative again) until the
   optimality test passes, the iteration budget is spent, or a restart gains nothing.
 - least_squares (SciPy TRF) on r with the Jacobian, for bound-only problems;
   linear constraints are mapped to bounds where they can be
   (orchestrator.matching.bound_map). On a chi-square it ends at the first iterate
   with at most polish_gain (POLISH_GAIN) of gain left.
Under a robust loss the Jacobian differences the plain residual and applies dr'/dr by the
chain rule (Evaluation.differenced, Evaluation.chained).
Either way the status is "converged" only when the convergence test of
orchestrator.matching.optimality passes (the Gauss-Newton model's gain left is
negligible on the cost's scale, or no step is left); otherwise "stopped" with the
reason, the gain left and omega.
An evaluation without a residual (the robust objective's aggregate with k > 0) gets its
gradient from forward differences of the cost itself. A design the FMU rejects
scores `penalty` (in phi). A stop request (`should_stop()` true, checked
before each batch of flights) returns the best feasible point so far with
status "interrupted"; a run in which no flight succeeded has status "failed".
"""

import time
from dataclasses import dataclass, field

import numpy as np

from .bound_map import bound_map
from .design_space import DesignSpace
from .evaluation import Evaluation
from .jacobian import difference_points, slope
from .optimality import CHI_SQUARE_GAIN, Optimality, converged, gain_scale, optimality
from .residual import with_factors
from .status import RunStatus
from .weighting import weighted_cost

METHODS = ("SLSQP", "least_squares")
JACOBIANS = ("forward", "central")
OPTIMALITY_TOLERANCE = 1e-6
"""Default omega tolerance: the Gauss-Newton step still to take is at most 1e-6 of each
parameter's bound range (orchestrator.matching.optimality)."""
POLISH_GAIN = 1e-7
"""least_squares on a chi-square cost ends at the first iterate whose Gauss-Newton gain left is at
most this (chi-square units): the model's optimum is then within sqrt(1e-7) = 3e-4 of a
Cramer-Rao bound in the worst direction, where TRF's own ftol (1e-12 of the cost) went on
polishing digits the data do not hold."""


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
    optimality: float = float("nan")            # omega at `design` (nan: not computed)
    optimality_tolerance: float = OPTIMALITY_TOLERANCE
    method: str = "SLSQP"
    predicted_gain: float = float("nan")        # the cost the Gauss-Newton step would still gain
    gain_tolerance: float = float("nan")        # converged at most this x its scale (matching.optimality)
    gain_scale: str = "cost"                    # "chi-square" (one unit) or "cost" (the cost itself)


@dataclass
class OptimizationResult:
    status: str
    message: str
    best: LocalOptimum
    local_optima: list
    history: list
    evaluations: int
    wall_time_s: float


@dataclass(frozen=True)
class Settings:
    """How one run minimises (optimization.* keys): built once from the section (of) and passed
    whole; dataclasses.replace for a run that differs (a profile's, a test's)."""

    penalty: float
    ftol: float
    max_iterations: int
    fd_step: float
    method: str = "SLSQP"
    jacobian: str = "forward"
    optimality_tolerance: float = OPTIMALITY_TOLERANCE
    chi_square: bool = False        # the cost is a chi-square (orchestrator.matching.optimality)
    polish_gain: float = POLISH_GAIN    # least_squares on a chi-square: ends once the gain left is below this

    def __post_init__(self):
        if self.method not in METHODS or self.jacobian not in JACOBIANS:
            raise ValueError(f"method {self.method!r} (one of {METHODS}), jacobian {self.jacobian!r} "
                             f"(one of {JACOBIANS})")
        if not 0.0 <= self.polish_gain <= CHI_SQUARE_GAIN:     # polished is then converged
            raise ValueError(f"polish_gain {self.polish_gain:g}: between 0 and {CHI_SQUARE_GAIN:g}")

    @classmethod
    def of(cls, config) -> "Settings":
        """From an Optimization section (orchestrator.config.scenario)."""
        return cls(config.penalty, config.ftol, config.max_iterations, config.finite_difference_step,
                   config.method, config.jacobian, config.optimality_tolerance, config.chi_square_cost)


class StopRequested(Exception):
    """Raised inside the objective when a stop was requested; ends one run."""


class _Polished(Exception):
    """Raised inside least_squares' Jacobian at an iterate whose gain left is below polish_gain."""


def never_stop() -> bool:
    return False


class _Objective:
    """The scaled cost and residual with a cache, a flight count, the best feasible point
    seen and the first failure's reason."""

    def __init__(self, space: DesignSpace, engine, penalty: float, fd_step: float, should_stop=never_stop,
                 factors=None, jacobian: str = "forward"):
        self.space, self.engine, self.penalty, self.fd_step = space, engine, penalty, fd_step
        self.should_stop = should_stop
        self.factors = factors
        self.jacobian_kind = jacobian
        self.cache: dict[bytes, Evaluation] = {}
        self.jacobians: dict[bytes, tuple[np.ndarray, np.ndarray] | None] = {}
        self.scale = 1.0
        self.count = 0
        self.best: tuple[float, np.ndarray, Evaluation] | None = None
        self.first_failure = ""

    def _evaluate(self, points: list[np.ndarray], *, stoppable: bool = True) -> list[Evaluation]:
        missing = list({z.tobytes(): z for z in points if z.tobytes() not in self.cache}.values())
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

    def refine_step(self) -> bool:
        """A finer finite-difference step (fd_step / STEP_REFINEMENT, down to FINEST_STEP), its
        Jacobians computed anew; False when it is the finest already. For a run that stalls with
        gain left: where the residual curves on the scale of the step (a parameter determined to
        less than the step), the difference quotient is not the local slope and the solver's
        model points the wrong way."""
        if self.fd_step <= FINEST_STEP:
            return False
        self.fd_step = max(self.fd_step / STEP_REFINEMENT, FINEST_STEP)
        self.jacobians.clear()
        return True

    def refined(self, message: str, given: float) -> str:
        """`message`, with the refined step when the run refined it."""
        return message if self.fd_step == given else f"{message}; finite-difference step refined to {self.fd_step:g}"

    def scaled(self, evaluation: Evaluation) -> float:
        return self.cost(evaluation) / self.scale if evaluation.ok else self.penalty

    def value(self, z) -> float:
        return self.scaled(self._evaluate([np.asarray(z, dtype=float)])[0])

    def residual(self, evaluation: Evaluation) -> np.ndarray | None:
        """The raw residual of the cost (channel factors applied); None without one."""
        if not evaluation.ok or evaluation.residual is None or evaluation.residual_channels is None:
            return None
        return with_factors(evaluation.residual, evaluation.residual_channels, self.factors)

    def differenced(self, evaluation: Evaluation) -> np.ndarray | None:
        """What the Jacobian differences (Evaluation.differenced, channel factors applied): the
        plain residual under a robust loss, else the residual; None without one."""
        plain = evaluation.differenced
        if self.residual(evaluation) is None or plain is None or evaluation.residual_channels is None:
            return None
        return with_factors(plain, evaluation.residual_channels, self.factors)

    def _steps(self, z: np.ndarray) -> list[tuple[np.ndarray, ...]]:
        """Per parameter: the perturbed points (orchestrator.matching.jacobian)."""
        return difference_points(z, self.fd_step, self.jacobian_kind)

    def raw_jacobian(self, z) -> tuple[np.ndarray, np.ndarray] | None:
        """(r, J_r) at z in raw cost units, J_r w.r.t. z; None when z has no residual.

        A perturbed flight the FMU rejects is replaced by the step to the other side
        (one-sided); a parameter both of whose sides fail gets a zero column. Under a robust
        loss the plain residual is differenced and carried to r' by the chain rule
        (Evaluation.chained): r' bends on the loss' scale, r only as the outputs do."""
        z = np.asarray(z, dtype=float)
        key = z.tobytes()
        if key in self.jacobians:
            return self.jacobians[key]
        steps = self._steps(z)
        points = [z] + [p for pair in steps for p in pair]
        evaluations = self._evaluate(points)
        r, plain = self.residual(evaluations[0]), self.differenced(evaluations[0])
        if r is None or plain is None:
            self.jacobians[key] = None
            return None
        columns, k = [], 1
        for pair in steps:
            found = [(p, self.differenced(e)) for p, e in zip(pair, evaluations[k:k + len(pair)], strict=True)]
            k += len(pair)
            columns.append(self._column(z, plain, found))
        result = (r, evaluations[0].chained(np.stack(columns, axis=1)))
        self.jacobians[key] = result
        return result

    def _column(self, z: np.ndarray, r: np.ndarray, found: list) -> np.ndarray:
        good = [(p, rp) for p, rp in found if rp is not None and rp.shape == r.shape]
        if len(good) == 2:
            (p1, r1), (p2, r2) = good
            return slope(p1, r1, p2, r2)
        if not good:
            i = int(np.argmax(np.abs(found[0][0] - z)))
            other = z.copy()
            other[i] = 2 * z[i] - found[0][0][i]
            retry = self.differenced(self._evaluate([other])[0])
            if retry is None or retry.shape != r.shape:
                return np.zeros_like(r)
            good = [(other, retry)]
        p, rp = good[0]
        return slope(p, rp, z, r)

    def gradient(self, z) -> np.ndarray:
        """d phi / dz: 2 J_r^T r / scale, or forward differences of phi without a residual."""
        z = np.asarray(z, dtype=float)
        pair = self.raw_jacobian(z)
        if pair is not None:
            r, J = pair
            return 2.0 * (J.T @ r) / self.scale
        points = [pair[0] for pair in difference_points(z, self.fd_step, "forward")]
        values = [self.scaled(e) for e in self._evaluate([z, *points])]
        return np.array([float(slope(p, np.asarray(v), z, np.asarray(values[0])))
                         for p, v in zip(points, values[1:], strict=True)])

    def polished(self, z: np.ndarray, gain: float) -> bool:
        """z is the best point and its Gauss-Newton gain left is at most `gain` (its Jacobian known)."""
        return self.best is not None and np.array_equal(self.best[1], z) and \
            self.optimality(z).predicted_decrease <= gain

    def optimality(self, z) -> Optimality:
        """omega at z (orchestrator.matching.optimality); nan without a residual."""
        z = np.asarray(z, dtype=float)
        pair = self.raw_jacobian(z)
        if pair is None:
            return Optimality(float("nan"), float("nan"), (), (), ())
        r, J = pair
        return optimality(2.0 * (J.T @ r), 2.0 * (J.T @ J), z, self.space.free, self.space.linear_rows())


def gauss_newton_transform(pair, scale: float, n: int) -> np.ndarray:
    """T with T^T H T = I for the Gauss-Newton Hessian H = 2 J_r^T J_r / scale (identity
    without a residual); eigenvalues below EIGEN_FLOOR x the largest are raised to it."""
    if pair is None:
        return np.eye(n)
    _r, J = pair
    H = 2.0 * (J.T @ J) / scale
    mu, V = np.linalg.eigh(H)
    if not mu[-1] > 0:
        return np.eye(n)
    mu = np.maximum(mu, EIGEN_FLOOR * mu[-1])
    return V / np.sqrt(mu)[None, :]


EIGEN_FLOOR = 1e-8
"""Smallest eigenvalue of the Gauss-Newton Hessian kept, relative to the largest (flat directions)."""


def _slsqp_round(objective: _Objective, origin: np.ndarray, T: np.ndarray, box: tuple, rows: list, record,
                 maxiter: int, ftol: float):
    """One SLSQP run in u (z = origin + T u) inside the box (low, high) and the linear rows.
    SLSQP holds general constraints to its own tolerance only, so z is clipped into the box
    and moved back onto any linear row it crosses."""
    from scipy.optimize import minimize  # here: commands that only fly never load scipy.optimize

    low, high = box

    def at(u):
        z = np.clip(origin + T @ u, low, high)
        for _name, a, b in rows:
            slack = a @ z - b
            if slack < 0:
                z = np.clip(z - slack * a / (a @ a), low, high)
        return z

    constraints = [{"type": "ineq", "fun": lambda u: origin + T @ u - low, "jac": lambda u: T},
                   {"type": "ineq", "fun": lambda u: high - origin - T @ u, "jac": lambda u: -T}]
    constraints += [{"type": "ineq", "fun": (lambda u, a=a, b=b: a @ (origin + T @ u) - b),
                     "jac": (lambda u, a=a: a @ T)} for _name, a, b in rows]
    return minimize(lambda u: objective.value(at(u)), np.zeros(len(origin)),
                    jac=lambda u: T.T @ objective.gradient(at(u)), method="SLSQP",
                    constraints=constraints, callback=lambda u: record(at(u)),
                    options={"maxiter": maxiter, "ftol": ftol})


def _run_slsqp(objective: _Objective, z0: np.ndarray, settings: Settings, record, reference: float
               ) -> tuple[str, str, int]:
    """SLSQP with the residual gradient, in rounds. Each round works in variables u with
    z = z_r + T u, T making the Gauss-Newton Hessian at z_r the identity (so SLSQP's first
    quasi-Newton model is the Gauss-Newton one), phi rescaled by the cost at z_r (ftol
    relative again), at most ROUND_ITERATIONS SLSQP iterations, and z kept in a trust box
    |z - z_r| <= delta (inside the bounds): after a round that gained, delta is twice the
    largest move it made (at most 1); after one that gained nothing it is quartered. Rounds go
    on until omega <= tolerance, the budget is spent, or IDLE_ROUNDS rounds in a row gain
    nothing (returns status, message, iterations)."""
    space = objective.space
    rows = space.linear_rows()
    n = len(space.free)
    if objective.residual(objective._evaluate([np.asarray(z0, dtype=float)], stoppable=False)[0]) is None:
        return _run_plain_slsqp(objective, z0, settings, record)
    z, iterations, message, delta, idle = np.asarray(z0, dtype=float), 0, "", TRUST_START, 0
    while True:
        start_eval = objective._evaluate([z], stoppable=False)[0]
        start_cost = objective.cost(start_eval) if start_eval.ok else np.inf
        objective.scale = start_cost if np.isfinite(start_cost) and start_cost > 0 else reference
        remaining = settings.max_iterations - iterations
        if remaining <= 0:
            limit = f"the iteration limit ({settings.max_iterations}) was reached"
            return RunStatus.STOPPED, f"{limit}; {message}", iterations
        T = gauss_newton_transform(objective.raw_jacobian(z), objective.scale, n)
        low, high = np.maximum(0.0, z - delta), np.minimum(1.0, z + delta)
        result = _slsqp_round(objective, z.copy(), T, (low, high), rows, record, min(remaining, ROUND_ITERATIONS),
                              settings.ftol)
        iterations += max(int(result.nit), 1)
        message = str(result.message)
        if objective.best is None:
            return RunStatus.FAILED, message, iterations
        best_cost, best_z, _ = objective.best
        if converged(objective.optimality(best_z), best_cost, settings.chi_square, settings.optimality_tolerance):
            return RunStatus.CONVERGED, objective.refined(f"the convergence test passed after an SLSQP round "
                                                          f"({message})", settings.fd_step), iterations
        if best_cost < start_cost * (1.0 - 1e-12):
            delta = min(1.0, max(2.0 * float(np.max(np.abs(best_z - z))), TRUST_FLOOR))
            z = best_z
            idle = 0
        else:
            delta, idle = delta / 4, idle + 1
            if idle >= IDLE_ROUNDS and objective.refine_step():
                z, delta, idle = best_z, TRUST_START, 0     # the model may be wrong, not the point optimal
            elif idle >= IDLE_ROUNDS:
                return RunStatus.STOPPED, f"no further decrease in {IDLE_ROUNDS} rounds from the best point " \
                                  f"(the local model no longer predicts the cost); SLSQP: {message}", iterations


def _run_plain_slsqp(objective: _Objective, z0: np.ndarray, settings: Settings, record) -> tuple[str, str, int]:
    """One SLSQP run on the cost alone (an objective without a residual, e.g. the robust
    mean): no optimality measure, so its end is reported as "stopped" with SLSQP's reason."""
    from scipy.optimize import minimize

    constraints = [{"type": "ineq", "fun": (lambda z, a=a, b=b: a @ z - b), "jac": (lambda z, a=a: a)}
                   for _name, a, b in objective.space.linear_rows()]
    result = minimize(objective.value, np.asarray(z0, dtype=float), jac=objective.gradient, method="SLSQP",
                      bounds=[(0.0, 1.0)] * len(z0), constraints=constraints, callback=record,
                      options={"maxiter": settings.max_iterations, "ftol": settings.ftol})
    if objective.best is None:
        return RunStatus.FAILED, str(result.message), int(result.nit)
    return RunStatus.STOPPED, f"SLSQP: {result.message} (no residual, so no optimality measure)", int(result.nit)


STEP_REFINEMENT = 100.0
FINEST_STEP = 1e-7
"""A stalled run's finest finite-difference step (a fraction of each bound range): the central
difference's rounding error, about 1e-16 |r| / h, stays below 1e-8 |r| there."""
TRUST_START = 0.25
"""The first round's trust box: a quarter of each bound range around the start."""
IDLE_ROUNDS = 2
ROUND_ITERATIONS = 8
"""SLSQP iterations per round: the Gauss-Newton scaling and the trust box are renewed this often."""
TRUST_FLOOR = 1e-6
"""The smallest trust box a gaining round leaves for the next."""
"""Rounds in a row without a decrease (the box quartered each time) that end the run as stopped."""


def _run_least_squares(objective: _Objective, z0: np.ndarray, settings: Settings, record, reference: float
                       ) -> tuple[str, str, int]:
    """SciPy least_squares (TRF) on r / sqrt(reference) in the bound-mapped variables, ended early on
    a chi-square at an iterate with at most polish_gain left (_Polished); when TRF ends with gain
    left (the convergence test fails), again from the best point on a finer finite-difference step
    (_Objective.refine_step), until the test passes, the step is the finest or the budget
    (max_iterations residual evaluations) is spent."""
    space = objective.space
    try:
        mapping = bound_map(space)
    except ValueError as error:
        return RunStatus.FAILED, f"least_squares: {error}", 0
    root = np.sqrt(reference)
    length, calls = [0], [0]

    def residual(w):
        calls[0] += 1
        z = mapping.to_z(w)
        r = objective.residual(objective._evaluate([z])[0])
        if r is None:           # rejected: a residual whose square is the penalty (in phi)
            return np.full(length[0], np.sqrt(objective.penalty / max(length[0], 1)))
        length[0] = len(r)
        return r / root

    def jacobian(w):
        z = mapping.to_z(w)
        pair = objective.raw_jacobian(z)
        if pair is None:
            return np.zeros((length[0], len(w)))
        record(z)
        if settings.chi_square and objective.polished(z, settings.polish_gain):
            raise _Polished
        return (pair[1] @ mapping.M) / root

    z, spent = np.asarray(z0, dtype=float), 0
    while True:
        w0 = np.clip(mapping.to_w(z), 0.0, 1.0)
        residual(w0)
        calls[0] = 0
        status, message, used = _trf(residual, jacobian, w0, settings, spent, calls)
        spent += used
        if objective.best is None:
            return RunStatus.FAILED, message, spent
        best_z = objective.best[1]
        if converged(objective.optimality(best_z), objective.best[0], settings.chi_square,
                     settings.optimality_tolerance):
            return RunStatus.CONVERGED, objective.refined(message, settings.fd_step), spent
        if status == 0 or spent >= settings.max_iterations:
            return RunStatus.STOPPED, objective.refined(f"the iteration limit was reached: {message}",
                                                        settings.fd_step), spent
        if not objective.refine_step():
            return RunStatus.STOPPED, objective.refined(f"TRF stopped: {message}", settings.fd_step), spent
        z = best_z          # TRF ended with gain left: again from the best point, on the finer step


def _trf(residual, jacobian, w0: np.ndarray, settings: Settings, spent: int, calls: list
         ) -> tuple[int | None, str, int]:
    """(TRF's status, its message, residual evaluations) of one least_squares run from w0; status
    None when the Jacobian ended it polished (calls[0]: the residual evaluations so far; the
    convergence test then passes, polish_gain being below its tolerance)."""
    from scipy.optimize import least_squares  # here: commands that only fly never load scipy.optimize

    try:
        result = least_squares(residual, w0, jac=jacobian, bounds=(0.0, 1.0), method="trf",
                               ftol=max(settings.ftol, 1e-15), xtol=1e-15, gtol=1e-15, x_scale=1.0,
                               max_nfev=max(settings.max_iterations - spent, 1))
    except _Polished:
        return None, f"the gain left fell to at most {settings.polish_gain:g} chi-square", calls[0]
    return int(result.status), str(result.message), int(result.nfev)


def minimise_from(label: str, z0: np.ndarray, space: DesignSpace, engine, settings: Settings, *, history: list,
                  on_iteration=None, started: float | None = None, should_stop=never_stop,
                  factors=None) -> LocalOptimum:
    """One run from scaled start z0 under `settings`; appends IterationRecords to `history`.

    The start is always evaluated, so even a run stopped at once has a best point.
    """
    started = time.perf_counter() if started is None else started
    objective = _Objective(space, engine, settings.penalty, settings.fd_step, should_stop, factors,
                           settings.jacobian)
    z0 = np.asarray(z0, dtype=float)
    start_eval = objective._evaluate([z0], stoppable=False)[0]
    reference = objective.cost(start_eval) if start_eval.ok and objective.cost(start_eval) > 0 else 1.0
    objective.scale = reference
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
    omega = gain = float("nan")
    try:
        run = _run_least_squares if settings.method == "least_squares" else _run_slsqp
        status, message, _n = run(objective, z0, settings, record, reference)
    except StopRequested:
        status, message = RunStatus.INTERRUPTED, "interrupted (stop signal); best point so far"
    if objective.best is None:
        best_z, best_eval = z0, start_eval
        if status != RunStatus.INTERRUPTED:
            status, message = RunStatus.FAILED, f"no candidate could be scored; the first failure: " \
                                        f"{objective.first_failure or 'infeasible start'}"
    else:
        _, best_z, best_eval = objective.best
        if status != RunStatus.INTERRUPTED:
            try:
                final = objective.optimality(best_z)
                omega, gain = final.measure, final.predicted_decrease
            except StopRequested:
                status, message = RunStatus.INTERRUPTED, "interrupted (stop signal); best point so far"
    gain_tolerance, scale, scale_name = gain_scale(objective.cost(best_eval), settings.chi_square)
    if status in (RunStatus.CONVERGED, RunStatus.STOPPED):
        unit = " chi-square" if settings.chi_square else ""
        message = (f"{message} (gain left {gain:.3g}{unit}, tolerance {gain_tolerance * scale:.3g}{unit}; "
                   f"optimality {omega:.3g}, tolerance {settings.optimality_tolerance:g})")
    return LocalOptimum(label, space.to_design(z0), space.to_design(best_z), best_eval.J,
                        start_eval.J, status, message, max(iterations[0] - 1, 0), objective.count,
                        space.active(best_z), objective.cost(best_eval), tuple(best_eval.J_channels),
                        omega, settings.optimality_tolerance, settings.method, gain, gain_tolerance, scale_name)


def optimise(space: DesignSpace, engine, starts: list[tuple[str, dict]], settings: Settings, *, on_iteration=None,
             should_stop=never_stop, factors=None) -> OptimizationResult:
    """The chosen solver (settings) from each start in turn; the best local optimum wins. Stops
    early when `should_stop()` turns true."""
    started = time.perf_counter()
    history: list[IterationRecord] = []
    optima: list[LocalOptimum] = []
    for label, design in starts:
        optimum = minimise_from(label, space.to_scaled(design), space, engine, settings, history=history,
                                on_iteration=on_iteration, started=started, should_stop=should_stop,
                                factors=factors)
        optima.append(optimum)
        if optimum.status == RunStatus.INTERRUPTED:
            break
    finite = [o for o in optima if np.isfinite(o.cost)]
    best = min(finite, key=lambda o: o.cost) if finite else optima[0]
    status, message = best.status, best.message
    if optima[-1].status == RunStatus.INTERRUPTED:
        status, message = RunStatus.INTERRUPTED, optima[-1].message
    return OptimizationResult(status, message, best, optima, history,
                              sum(o.evaluations for o in optima), time.perf_counter() - started)
