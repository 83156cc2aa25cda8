"""The candidate's design space: free parameters, bounds, linear constraints, scaling.

Scaled coordinates z map each bound range to [0, 1]: x = lower + z (upper - lower),
so the optimiser works on order-1 numbers whatever the units.
"""

from dataclasses import dataclass

import numpy as np

from ..config.parameters import FREE_PARAMETERS
from ..config.scenario import LinearConstraint, Optimization, Scenario


@dataclass(frozen=True)
class DesignSpace:
    free: tuple[str, ...]
    lower: np.ndarray
    upper_bounds: np.ndarray
    constraints: tuple[LinearConstraint, ...]
    fixed: dict  # values of the candidate's non-free design parameters

    @classmethod
    def from_config(cls, optimization: Optimization, candidate_parameters: dict) -> "DesignSpace":
        free = optimization.free
        return cls(free,
                   np.array([optimization.bounds[p][0] for p in free]),
                   np.array([optimization.bounds[p][1] for p in free]),
                   optimization.constraints,
                   {k: candidate_parameters[k] for k in FREE_PARAMETERS
                    if k not in free and k in candidate_parameters})

    @classmethod
    def for_scenario(cls, scenario: Scenario) -> "DesignSpace":
        """The scenario's optimisation space around its candidate's own values."""
        return cls.from_config(scenario.optimization, scenario.fmu_parameters(scenario.objective.candidate))

    @property
    def span(self) -> np.ndarray:
        return self.upper_bounds - self.lower

    def to_scaled(self, design: dict) -> np.ndarray:
        return (np.array([design[p] for p in self.free]) - self.lower) / self.span

    def to_design(self, z) -> dict:
        values = self.lower + np.asarray(z, dtype=float) * self.span
        return {**self.fixed, **{p: float(v) for p, v in zip(self.free, values, strict=False)}}

    def linear_rows(self) -> list[tuple[str, np.ndarray, float]]:
        """Each constraint as (name, a, b) with a . z >= b in scaled coordinates."""
        rows = []
        for c in self.constraints:
            coefficients = np.array([c.coefficients.get(p, 0.0) for p in self.free])
            offset = sum(v * self.fixed.get(k, 0.0) for k, v in c.coefficients.items() if k not in self.free)
            # sum c_p x_p = a_z . z + c . lower + offset
            a = coefficients * self.span
            base = float(coefficients @ self.lower) + offset
            if c.lower is not None:
                rows.append((f"{c.name} (lower)", a, c.lower - base))
            if c.upper is not None:
                rows.append((f"{c.name} (upper)", -a, base - c.upper))
        return rows

    def slacks(self, z) -> dict:
        """Scaled slack of each constraint row (>= 0 feasible)."""
        z = np.asarray(z, dtype=float)
        return {name: float(a @ z - b) for name, a, b in self.linear_rows()}

    def feasible(self, z, tolerance: float = 1e-9) -> bool:
        z = np.asarray(z, dtype=float)
        return bool(np.all(z >= -tolerance) and np.all(z <= 1 + tolerance)
                    and all(s >= -tolerance for s in self.slacks(z).values()))

    def upper(self, names: list[str], design: dict) -> float:
        """Largest feasible value of one free parameter, the others as in `design`."""
        return self._extreme(names[0], design, +1)

    def clip(self, name: str, value: float, design: dict) -> float:
        """`value` moved into the parameter's feasible interval, the others as in `design`."""
        low = self._extreme(name, design, -1)
        high = self._extreme(name, design, +1)
        return float(min(max(value, low), high))

    def _extreme(self, name: str, design: dict, direction: int) -> float:
        i = self.free.index(name)
        value = self.upper_bounds[i] if direction > 0 else self.lower[i]
        z = self.to_scaled({**design, name: self.lower[i]})
        for _label, a, b in self.linear_rows():
            if a[i] == 0:
                continue
            rest = a @ z - a[i] * z[i]
            limit_z = (b - rest) / a[i]           # a_i z_i >= b - rest
            limit = self.lower[i] + limit_z * self.span[i]
            if a[i] > 0 and direction < 0:
                value = max(value, limit)
            if a[i] < 0 and direction > 0:
                value = min(value, limit)
        return float(value)

    def active(self, z, tolerance: float = 1e-6) -> list[str]:
        """Names of bounds and constraints active at z."""
        z = np.asarray(z, dtype=float)
        names = [f"{p} = lower bound" for p, v in zip(self.free, z, strict=False) if v <= tolerance]
        names += [f"{p} = upper bound" for p, v in zip(self.free, z, strict=False) if v >= 1 - tolerance]
        names += [name for name, slack in self.slacks(z).items() if abs(slack) <= tolerance]
        return names

    def spread_starts(self, count: int, seed: int = 0) -> list[np.ndarray]:
        """`count` feasible scaled points spread by a scrambled Sobol sequence (none: no
        import of scipy.stats, 0.4 s)."""
        if count <= 0:
            return []
        from scipy.stats import qmc

        sampler = qmc.Sobol(d=len(self.free), scramble=True, seed=seed)
        starts: list[np.ndarray] = []
        while len(starts) < count:
            for z in sampler.random(max(8, 2 * count)):
                if self.feasible(z) and len(starts) < count:
                    starts.append(z)
        return starts
