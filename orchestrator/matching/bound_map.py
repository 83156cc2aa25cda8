"""Linear constraints written as bounds, for solvers that take bounds only (least_squares TRF).

A constraint lower <= sum_p c_p x_p <= upper on the design becomes a bound on a
new variable s = sum_p c_p x_p that replaces one parameter e of the form
(x_e = (s - sum_{p != e} c_p x_p) / c_e). That is exact when:
 - the constraints on the same linear form (the same coefficients) merge into
   one interval, and each form eliminates its own parameter, one that no other
   form uses;
 - e's own bounds are implied by the box of the remaining variables (interval
   arithmetic), so dropping them loses nothing.
The example's I_lower and I_upper (3 + m x_max^2 <= I <= 6 + m x_max^2) are one
form, s = I - m x_max^2 in [3, 6]; I's bounds [3, 6.234375] follow from s and m.
A constraint on one parameter only tightens its bounds (to one value, where they
meet: that variable then moves nothing). Anything else raises ValueError naming
the constraint.

The solver's variables w lie in [0, 1]^n, each the scaled position within its
(new) bounds; the map to the design space's z is affine, z = M w + z0.
"""

from dataclasses import dataclass

import numpy as np

from .design_space import DesignSpace

IMPLIED_TOLERANCE = 1e-12
"""Relative slack allowed when checking that an eliminated parameter's bounds are implied."""


@dataclass(frozen=True)
class BoundMap:
    """w in [0, 1]^n <-> z (the design space's scaled parameters): z = M w + z0."""

    names: tuple[str, ...]          # the variables: free parameters and "s(<form>)" sums
    M: np.ndarray
    z0: np.ndarray

    def to_z(self, w) -> np.ndarray:
        return self.M @ np.asarray(w, dtype=float) + self.z0

    def to_w(self, z) -> np.ndarray:
        """The w of z; where a constraint pins a variable (its bounds meet: M's column is 0, as at
        a profile point of I that leaves m one value), that variable's w is 0 (least squares)."""
        return np.linalg.lstsq(self.M, np.asarray(z, dtype=float) - self.z0, rcond=None)[0]


def _forms(space: DesignSpace) -> dict:
    """Constraints grouped by their coefficients over the free parameters: form -> [lower, upper, names]."""
    forms: dict = {}
    for c in space.constraints:
        coefficients = tuple(float(c.coefficients.get(p, 0.0)) for p in space.free)
        offset = sum(v * space.fixed.get(k, 0.0) for k, v in c.coefficients.items() if k not in space.free)
        entry = forms.setdefault(coefficients, [-np.inf, np.inf, []])
        if c.lower is not None:
            entry[0] = max(entry[0], c.lower - offset)
        if c.upper is not None:
            entry[1] = min(entry[1], c.upper - offset)
        entry[2].append(c.name)
    return forms


def bound_map(space: DesignSpace) -> BoundMap:
    """The affine map for `space`'s constraints; ValueError for one that is not a bound."""
    n = len(space.free)
    lower, upper = space.lower.astype(float).copy(), space.upper_bounds.astype(float).copy()
    sums = []                                   # (eliminated index, coefficients, s_lower, s_upper, names)
    for coefficients, (s_low, s_high, names) in _forms(space).items():
        c = np.array(coefficients)
        used = np.flatnonzero(c)
        label = " and ".join(names)
        if len(used) == 1:                      # c_i x_i in [s_low, s_high]: a tighter bound on x_i
            i = used[0]
            low, high = sorted((s_low / c[i], s_high / c[i]))
            lower[i], upper[i] = max(lower[i], low), min(upper[i], high)
            continue
        sums.append((used, c, s_low, s_high, label))
    if np.any(lower > upper):
        raise ValueError("the constraints on single parameters leave an empty box")
    eliminated: dict[int, tuple] = {}
    for used, c, s_low, s_high, label in sums:
        others = [int(i) for u in sums if u[0] is not used for i in u[0]]
        choices = [int(i) for i in used if int(i) not in others and int(i) not in eliminated]
        if not choices or not (np.isfinite(s_low) and np.isfinite(s_high)):
            raise ValueError(f"constraint {label} cannot be written as a bound (it shares every "
                             f"parameter with another constraint, or is one-sided); use method SLSQP")
        e = max(choices, key=lambda i: abs(c[i]) * (upper[i] - lower[i]))
        rest = [int(i) for i in used if int(i) != e]
        # x_e = (s - sum_rest c_p x_p) / c_e over the box of s and the rest must lie in x_e's bounds
        span = [s_low, s_high]
        for p in rest:
            terms = (c[p] * lower[p], c[p] * upper[p])
            span = [span[0] - max(terms), span[1] - min(terms)]
        implied = sorted(v / c[e] for v in span)
        slack = IMPLIED_TOLERANCE * max(1.0, abs(lower[e]), abs(upper[e]))
        if implied[0] < lower[e] - slack or implied[1] > upper[e] + slack:
            raise ValueError(f"constraint {label}: eliminating {space.free[e]} would lose its bounds "
                             f"[{lower[e]:g}, {upper[e]:g}] (implied [{implied[0]:g}, {implied[1]:g}]); "
                             f"use method SLSQP")
        eliminated[e] = (c, s_low, s_high)
    # x = A_x v + x0 with v the variables in SI; w = (v - v_low) / (v_high - v_low); z = (x - lower_s) / span_s
    A = np.zeros((n, n))
    v_low, v_high = lower.copy(), upper.copy()
    names = list(space.free)
    for i in range(n):
        if i not in eliminated:
            A[i, i] = 1.0
            continue
        c, s_low, s_high = eliminated[i]
        v_low[i], v_high[i] = s_low, s_high
        names[i] = "s(" + " ".join(f"{c[k]:+g} {space.free[k]}" for k in np.flatnonzero(c)) + ")"
        A[i, i] = 1.0 / c[i]
        for k in np.flatnonzero(c):
            if k != i:
                A[i, k] = -c[k] / c[i]
    width = v_high - v_low
    M = (A * width[None, :]) / space.span[:, None]
    z0 = (A @ v_low - space.lower) / space.span
    return BoundMap(tuple(names), M, z0)
