"""What the data determine best: the Fisher matrix's eigen-directions, and named physical
combinations with their bounds (docs/matching.md, "Well-determined combinations").

With F the Fisher information in the scaled parameters z (each bound range = 1;
orchestrator.matching.information), F = sum_i lambda_i u_i u_i^T: the linear combination
u_i . z is determined to 1 / sqrt(lambda_i) (bound ranges), the largest lambda first. A
function g(x) of the SI parameters has the delta-method bound (Klein & Morelli 2006, sec. 6.4)

    var g = grad_z g^T Cov_z grad_z g,   grad_z g = (dg/dx_i) span_i

and its direction grad_z g / |grad_z g| is compared with each u_i: |cos| near 1 says the
eigen-direction is that physical combination. Pure computation.
"""

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np


def _transverse(x: dict) -> float:
    return x["I"] - x["m"] * x["x_cm"] ** 2


def _ratio_gradient(x: dict) -> dict:
    """d(Ixx / d) with d = I - m x_cm^2."""
    d, ixx = _transverse(x), x["Ixx"]
    return {"Ixx": 1.0 / d, "I": -ixx / d ** 2, "m": ixx * x["x_cm"] ** 2 / d ** 2,
            "x_cm": 2.0 * ixx * x["m"] * x["x_cm"] / d ** 2}


@dataclass(frozen=True)
class Combination:
    """A named function of the parameters, with its gradient (SI)."""
    name: str
    parameters: tuple[str, ...]
    value: Callable[[dict], float]
    gradient: Callable[[dict], dict]
    meaning: str


COMBINATIONS = (
    Combination("C_A_scale/m", ("C_A_scale", "m"), lambda x: x["C_A_scale"] / x["m"],
                lambda x: {"C_A_scale": 1.0 / x["m"], "m": -x["C_A_scale"] / x["m"] ** 2},
                "the axial deceleration's scale: drag over mass is what the speed history measures"),
    Combination("I - m x_cm^2", ("I", "m", "x_cm"), _transverse,
                lambda x: {"I": 1.0, "m": -x["x_cm"] ** 2, "x_cm": -2.0 * x["m"] * x["x_cm"]},
                "the transverse moment of inertia about the centre of mass (the pitch and yaw dynamics')"),
    Combination("Ixx/(I - m x_cm^2)", ("Ixx", "I", "m", "x_cm"),
                lambda x: x["Ixx"] / _transverse(x), _ratio_gradient,
                "the inertia ratio (the coning frequency's)"),
)
"""The known forms for this vehicle; one is reported when all its parameters are free."""
PARAMETER_ALONE = "the parameter alone"
MATCH_COSINE = 0.9
"""|cos| between an eigen-direction and a combination's gradient at or above this names it."""


def parameter(name: str) -> Combination:
    """One parameter alone, as a combination."""
    return Combination(name, (name,), lambda x: x[name], lambda x: {name: 1.0}, PARAMETER_ALONE)


def _gradient_z(combination: Combination, values: dict, free: Sequence[str], span) -> np.ndarray:
    grad = combination.gradient(values)
    return np.array([grad.get(name, 0.0) * s for name, s in zip(free, span, strict=True)])


def named_bounds(free: Sequence[str], values: dict, span, covariances: dict) -> list[dict]:
    """Each combination whose parameters are all free, then each free parameter alone: its value,
    and per covariance (name -> Cov_z) its bound and the bound relative to |value|."""
    rows = []
    singles = [parameter(name) for name in free]
    for combination in (*[c for c in COMBINATIONS if set(c.parameters) <= set(free)], *singles):
        g = float(combination.value(values))
        grad = _gradient_z(combination, values, free, span)
        row = {"name": combination.name, "value": g, "meaning": combination.meaning}
        for key, cov in covariances.items():
            sd = math.sqrt(max(float(grad @ np.asarray(cov) @ grad), 0.0))
            row[key] = {"bound": sd, "relative": sd / abs(g) if g else math.inf}
        rows.append(row)
    return rows


def eigen_directions(fisher, free: Sequence[str], values: dict, span) -> list[dict]:
    """F's eigen-directions, the best determined first: eigenvalue, bound 1 / sqrt(lambda) (bound
    ranges), the unit coefficient vector on z (sign: its largest coefficient positive), and the
    known combination it matches, if any (|cos| >= MATCH_COSINE)."""
    F = np.asarray(fisher, dtype=float)
    lam, vectors = np.linalg.eigh(F)
    known = [(c, _gradient_z(c, values, free, span)) for c in COMBINATIONS if set(c.parameters) <= set(free)]
    known += [(parameter(n), np.eye(len(free))[i]) for i, n in enumerate(free)]
    directions = []
    for i in np.argsort(lam)[::-1]:
        u = vectors[:, i]
        u = u * np.sign(u[np.argmax(np.abs(u))])
        match, cosine = None, 0.0
        for combination, grad in known:
            norm = float(np.linalg.norm(grad))
            c = abs(float(u @ grad)) / norm if norm else 0.0
            if c > cosine:
                match, cosine = combination.name, c
        directions.append({"eigenvalue": float(lam[i]),
                           "bound": 1.0 / math.sqrt(lam[i]) if lam[i] > 0 else math.inf,
                           "coefficients": dict(zip(free, u.tolist(), strict=True)),
                           "matches": match if cosine >= MATCH_COSINE else None, "cosine": cosine,
                           "closest": match})
    return directions


def direction_text(direction: dict, digits: int = 2) -> str:
    """u . z written out: '+0.98 m +0.17 C_A_scale' (coefficients below 0.05 left out)."""
    terms = [f"{c:+.{digits}f} {n}" for n, c in sorted(direction["coefficients"].items(), key=lambda t: -abs(t[1]))
             if abs(c) >= 0.05]
    return " ".join(terms)
