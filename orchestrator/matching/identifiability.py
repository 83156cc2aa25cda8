"""What the trajectory determines: Fisher information, Cramer-Rao bounds, flat directions.

From the output sensitivities S (orchestrator.matching.sensitivity; scaled
parameters z, each bound range = 1) and the residual r at the optimum
(docs/method.md, "Identifiability"):

    Fisher information  F = sum_n sum_c S_c(t_n)^T S_c(t_n) / sigma_c^2, its Cramer-Rao
        bounds and correlations (orchestrator.matching.information; sigma_c stated in
        objective.noise, or that module's noise estimate)
    cost curvature      G = sum_c f_c W_c integral S_c^T S_c dt, g = sum_c f_c W_c integral S_c r_c dt
        (Gauss-Newton: cost(z + d) ~ cost + 2 g.d + d^T G d)
    flatness            Delta_i = (2 |g_i| + G_ii) / cost: the relative change of the cost
                        for a move of one whole bound range of parameter i (others held);
                        the same along each eigenvector v_k of G: (2 |g.v_k| + mu_k) / cost.

A parameter or direction with Delta < FLAT_THRESHOLD is flat: the trajectory
does not determine it, and the optimiser's value along it is set by its start
and path (SLSQP's ftol is 1e-6 of the cost). References: Maine & Iliff, NASA
RP-1168 (1986), Ch. 4-5; Jategaonkar, Flight Vehicle System Identification
(AIAA 2006), Ch. 4 (Fisher matrix, Cramer-Rao bounds, correlations).
Pure computation.
"""

from dataclasses import dataclass

import numpy as np

from rv6dof.frames import STATE_NAMES

from .information import cramer_rao, fisher_information, noise_estimate
from .residual import trapezoid_weights
from .sensitivity import Sensitivity

FLAT_THRESHOLD = 0.01
"""A whole bound range moves the cost by < 1 %: the RMS tracking error by < 0.5 %, a tenth of
the example's SMM tolerance of 5 %, and far below what separates designs in the method's
tables; yet some 10^4 times SLSQP's ftol, so the optimiser drifts freely along it."""
DOMINANT = 0.9
"""A flat direction is attributed to a parameter whose share of the (unit) eigenvector exceeds this."""


@dataclass(frozen=True)
class Flat:
    """A flat parameter or direction, and the words that name it."""

    kind: str                   # parameter | direction
    parameter: str | None       # the parameter it is attributed to (None: no dominant one)
    vector: tuple               # unit vector in scaled parameters
    relative_change: float      # Delta
    words: str


@dataclass(frozen=True)
class Identifiability:
    free: tuple[str, ...]
    channels: tuple[str, ...]
    noise: tuple                    # sigma per weighted channel (SI)
    noise_source: tuple             # "stated" | "estimated" per weighted channel
    samples: int                    # time points per channel
    sensitivity_rms: np.ndarray     # (n_channels, n): RMS over time of S, SI per bound range
    curvature_share: np.ndarray     # (n_channels, n): share of G_ii from each channel
    fisher: np.ndarray              # (n, n), scaled parameters
    eigenvalues: np.ndarray         # of F, ascending
    eigenvectors: np.ndarray        # columns
    condition: float
    correlation: np.ndarray
    crlb_scaled: np.ndarray
    crlb: np.ndarray                # SI
    cost: float
    gradient: np.ndarray            # g (scaled)
    curvature: np.ndarray           # G (scaled)
    relative_change: np.ndarray     # Delta_i per parameter
    flat: tuple[Flat, ...]

    @property
    def flat_parameters(self) -> list[str]:
        """Parameters a flat parameter or flat direction is attributed to (order of `free`)."""
        names = {f.parameter for f in self.flat if f.parameter}
        return [p for p in self.free if p in names]


def channel_noise(sensitivity: Sensitivity, noise) -> tuple[np.ndarray, tuple]:
    """sigma per weighted channel: objective.noise where stated, else the residual RMS."""
    sigma, source = [], []
    for k, name in enumerate(sensitivity.channels):
        stated = noise[STATE_NAMES.index(name)] if noise is not None else None
        if stated is not None:
            sigma.append(float(stated))
            source.append("stated")
        else:
            sigma.append(noise_estimate(sensitivity.residual[:, k]))
            source.append("estimated")
    return np.array(sigma), tuple(source)


def analyse(sensitivity: Sensitivity, weights, factors, noise, span, cost: float,
            design: dict, threshold: float = FLAT_THRESHOLD) -> Identifiability:
    """The report's numbers at the sensitivity's centre.

    weights: W (11, STATE_NAMES order); factors: the cost's channel factors (None: 1);
    noise: objective.noise (11 sigmas or None each, or None); span: bound ranges (SI);
    cost: the minimised cost at the centre; design: the centre (SI), for naming directions.
    """
    S, r = sensitivity.S, sensitivity.residual
    index = [STATE_NAMES.index(c) for c in sensitivity.channels]
    f = np.ones(len(STATE_NAMES)) if factors is None else np.asarray(factors, dtype=float)
    channel_weight = np.asarray(weights, dtype=float)[index] * f[index]
    sigma, source = channel_noise(sensitivity, noise)
    with np.errstate(divide="ignore"):
        whitening = np.where(sigma > 0, 1.0 / sigma, 0.0)
    fisher = fisher_information((S * whitening[None, :, None]).reshape(-1, S.shape[-1]))
    eigenvalues, eigenvectors = np.linalg.eigh(fisher)
    condition = float(eigenvalues[-1] / eigenvalues[0]) if eigenvalues[0] > 0 else float("inf")
    bounds = cramer_rao(fisher)
    crlb_scaled, correlation = bounds.scaled, bounds.correlation
    quadrature = trapezoid_weights(sensitivity.times)
    per_channel = np.einsum("t,tci,tci,c->ci", quadrature, S, S, channel_weight)
    curvature = np.einsum("t,tci,tcj,c->ij", quadrature, S, S, channel_weight)
    gradient = np.einsum("t,tci,tc,c->i", quadrature, S, r, channel_weight)
    with np.errstate(divide="ignore", invalid="ignore"):
        share = np.where(per_channel.sum(axis=0) > 0, per_channel / per_channel.sum(axis=0), 0.0)
    relative = _relative(2 * np.abs(gradient) + np.diag(curvature), cost)
    flat = flat_findings(sensitivity.free, gradient, curvature, cost, relative, span, design, threshold)
    return Identifiability(sensitivity.free, sensitivity.channels, tuple(sigma), source, len(sensitivity.times),
                           np.sqrt(np.mean(S**2, axis=0)), share, fisher, eigenvalues, eigenvectors,
                           condition, correlation, crlb_scaled, crlb_scaled * np.asarray(span), cost,
                           gradient, curvature, relative, flat)


def _relative(change, cost: float):
    change = np.asarray(change, dtype=float)
    if cost > 0:
        return change / cost
    return np.where(change > 0, np.inf, 0.0)


def flat_findings(free, gradient, curvature, cost, relative, span, design, threshold) -> tuple[Flat, ...]:
    """Flat parameters (others held), then flat eigen-directions of G that are not just one of them."""
    findings = []
    n = len(free)
    for i, name in enumerate(free):
        if relative[i] < threshold:
            findings.append(Flat("parameter", name, tuple(np.eye(n)[i]), float(relative[i]),
                                 f"{name}: a move over its whole bound range changes the cost by "
                                 f"{100 * relative[i]:.3g} % (others held)"))
    mu, vectors = np.linalg.eigh(curvature)
    for k in range(n):
        v = vectors[:, k] * np.sign(vectors[np.argmax(np.abs(vectors[:, k])), k])
        change = float(_relative(2 * abs(gradient @ v) + mu[k], cost))
        dominant = int(np.argmax(np.abs(v)))
        if change >= threshold or (abs(v[dominant]) > 0.999 and free[dominant] in
                                   {f.parameter for f in findings}):
            continue
        owner = free[dominant] if abs(v[dominant]) >= DOMINANT else None
        findings.append(Flat("direction", owner, tuple(float(x) for x in v), change,
                             f"{direction_words(free, v, span, design)}: a move of one bound range "
                             f"along it changes the cost by {100 * change:.3g} %"))
    return tuple(findings)


def direction_words(free, v, span, design) -> str:
    """'direction (m, I) ~ (1, +0.0156) (SI) (I_cm = I - m x_cm^2 nearly held)'."""
    si = {p: float(v[i] * span[i]) for i, p in enumerate(free) if abs(v[i]) >= 0.01}
    lead = max(si, key=lambda p: abs(si[p]))
    names = [lead] + [p for p in si if p != lead]
    ratios = ", ".join(f"{si[p] / si[lead]:+.3g}" if p != lead else "1" for p in names)
    text = f"direction ({', '.join(names)}) ~ ({ratios}) in SI"
    dm, dx, di = si.get("m", 0.0), si.get("x_cm", 0.0), si.get("I", 0.0)
    m, x = design.get("m", 0.0), design.get("x_cm", 0.0)
    d_icm = di - x * x * dm - 2 * m * x * dx
    size = abs(di) + abs(x * x * dm) + abs(2 * m * x * dx)
    if "m" in si and "I" in si and size > 0 and abs(d_icm) < 0.1 * size:
        text += " (I_cm = I - m x_cm^2 nearly held)"
    return text
