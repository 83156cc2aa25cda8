"""The convergence test that decides "converged" (docs/matching.md, "The convergence test").

In scaled parameters z (each bound range = 1), with the gradient g = 2 J_r^T r
and the Gauss-Newton Hessian H = 2 J_r^T J_r of the minimised cost, at a point z
with the active set A (bounds within ACTIVE_TOLERANCE, linear constraint rows
a . z >= b with slack within it):

 1. multipliers lambda >= 0 by non-negative least squares on g = sum_A lambda_k a_k;
    the KKT residual is rho = g - sum_A lambda_k a_k (0 at a KKT point);
 2. the binding rows (lambda_k > 0) span the face the optimum lies on; Z is an
    orthonormal basis of the directions that keep them;
 3. the Gauss-Newton step still to take on that face, s = Z (Z^T H Z)^+ Z^T rho:
    omega = ||s||_inf (a fraction of each bound range) and the cost it would still
    gain, the model's predicted decrease Delta = rho . s / 2 (cost units).

A run is "converged" when what is left to gain is negligible on a scale that
means something (`converged`): Delta <= CHI_SQUARE_GAIN when the cost is a
chi-square (every reference a file whose channels state their sigma: one unit is
what one standard deviation of the estimates is worth, so 0.01 puts them within
0.1 of their Cramer-Rao bounds of the model's optimum), Delta <= RELATIVE_GAIN of
the cost otherwise (a component reference: J's own scale); or when omega is at
most the step tolerance (optimization.optimality_tolerance: nothing left to move,
as at a zero-residual optimum, where the model's gain stays of the order of the
cost itself). Otherwise the run is "stopped" with the reason. result.json states
the test, Delta, its scale and omega. Pure computation.
"""

from dataclasses import dataclass

import numpy as np

OPTIMALITY_DEFINITION = ("s = Z (Z^T H Z)^+ Z^T rho: the Gauss-Newton step still to take on the face of the "
                         "binding constraints (rho: the KKT residual of the gradient 2 J_r^T r; H = 2 J_r^T J_r; "
                         "Z: directions keeping the binding constraints); omega = ||s||_inf, a fraction of each "
                         "bound range; predicted_gain = rho . s / 2, the cost it would still gain; converged when "
                         "predicted_gain <= gain_tolerance (in units of gain_scale: one unit of chi-square for "
                         "references with stated sigma, else the cost itself) or omega <= tolerance")
"""The test in words, for result.json."""
CHI_SQUARE_GAIN = 0.01
"""Converged when at most this much chi-square is left to gain (a cost whitened by stated sigma)."""
RELATIVE_GAIN = 1e-8
"""Converged when at most this fraction of the cost is left to gain (a component reference's J)."""


def gain_scale(cost: float, chi_square: bool) -> tuple[float, float, str]:
    """(tolerance, scale, its name) of the predicted gain: 0.01 of one chi-square unit, or
    RELATIVE_GAIN of the cost."""
    if chi_square:
        return CHI_SQUARE_GAIN, 1.0, "chi-square"
    return RELATIVE_GAIN, abs(cost), "cost"


def converged(measure: "Optimality", cost: float, chi_square: bool, step_tolerance: float) -> bool:
    """The convergence test (module docstring): the gain left negligible on its scale, or no step left."""
    tolerance, scale, _name = gain_scale(cost, chi_square)
    return bool(measure.measure <= step_tolerance or measure.predicted_decrease <= tolerance * scale)
ACTIVE_TOLERANCE = 1e-6
"""A bound or a constraint row counts as active within this scaled slack."""


@dataclass(frozen=True)
class Optimality:
    measure: float                  # omega: the remaining Gauss-Newton step (fraction of bound range)
    kkt: float                      # ||rho||_inf, the KKT residual of the gradient (cost units per range)
    gradient: tuple                 # g
    active: tuple                   # names of the active bounds and rows
    multipliers: tuple              # lambda of each active row
    predicted_decrease: float = float("nan")   # the cost the Gauss-Newton step would still gain (cost units)


def active_rows(z: np.ndarray, free: tuple, rows: list, tolerance: float = ACTIVE_TOLERANCE
                ) -> list[tuple[str, np.ndarray]]:
    """(name, a) of every active bound (z_i >= 0: e_i; z_i <= 1: -e_i) and linear row (a . z >= b)."""
    n = len(z)
    active = []
    for i, name in enumerate(free):
        if z[i] <= tolerance:
            active.append((f"{name} = lower bound", np.eye(n)[i]))
        if z[i] >= 1 - tolerance:
            active.append((f"{name} = upper bound", -np.eye(n)[i]))
    active += [(name, np.asarray(a, dtype=float)) for name, a, b in rows if a @ z - b <= tolerance]
    return active


def optimality(gradient, hessian, z, free: tuple, rows: list, tolerance: float = ACTIVE_TOLERANCE
               ) -> Optimality:
    """omega at z for the cost's gradient and Gauss-Newton Hessian (rows: DesignSpace.linear_rows()).
    SciPy is imported here: the module's definitions are read by commands that never solve."""
    from scipy.linalg import null_space
    from scipy.optimize import nnls

    g = np.asarray(gradient, dtype=float)
    H = np.asarray(hessian, dtype=float)
    n = len(g)
    active = active_rows(np.asarray(z, dtype=float), free, rows, tolerance)
    names = tuple(name for name, _a in active)
    if active:
        A = np.array([a for _name, a in active])       # (k, n): g = A^T lambda at a KKT point
        lam, _ = nnls(A.T, g)
        rho = g - A.T @ lam
        binding = A[lam > LAMBDA_FLOOR * max(1.0, float(np.max(lam)))]
    else:
        lam, rho, binding = np.zeros(0), g, np.zeros((0, n))
    Z = null_space(binding) if len(binding) else np.eye(n)
    if Z.shape[1] == 0:
        step = np.zeros(n)
    else:
        step = Z @ (np.linalg.pinv(Z.T @ H @ Z, rcond=PINV_RCOND) @ (Z.T @ rho))
    return Optimality(float(np.max(np.abs(step))) if n else 0.0, float(np.max(np.abs(rho))) if n else 0.0,
                      tuple(float(v) for v in g), names, tuple(float(v) for v in lam),
                      float(0.5 * rho @ step) if n else 0.0)


LAMBDA_FLOOR = 1e-12
"""A multiplier below this (relative to the largest) does not bind its row."""
PINV_RCOND = 1e-12
"""Directions with reduced curvature below this relative level take no step (flat)."""
