"""The Monte Carlo samples drawn from the scenario's robustness dispersions.

A sample's value is nominal + spread * u, with u ~ U(-1, 1) (uniform) or
u ~ N(0, 1) (normal); see orchestrator.config.robustness for the keys.

Reproducible whatever the engine: the variate of dispersion d in sample i comes
from its own stream SeedSequence(seed, spawn_key=(i, position of d in KEYS)),
so it depends on (seed, i, d) only, and adding a dispersion leaves the others'
draws as they were.
"""

from dataclasses import dataclass

import numpy as np

from ..config.robustness import Dispersion, Robustness
from ..config.scenario import Scenario
from ..matching.cases import Case
from .draws import first_draws


@dataclass(frozen=True)
class Sample:
    index: int
    case: Case
    values: dict        # dispersion key -> the value drawn, in the key's unit


def follows_design(dispersion: Dispersion, design: dict) -> bool:
    """A design dispersion, or a candidate's parameter that the design sets (a free C_A_scale):
    dispersed around the design's value, not the FMU's nominal."""
    return dispersion.kind == "design" or (dispersion.sets in design and dispersion.applies_to == "candidate")


def nominal_si(dispersion: Dispersion, scenario: Scenario, design: dict) -> float:
    kind, sets = dispersion.kind, dispersion.sets
    if follows_design(dispersion, design):
        return float(design[sets])
    if kind == "initial_state":
        return float(getattr(scenario.initial_state, sets))
    if kind == "environment":
        return float(scenario.environment[sets])
    return 1.0


def variates(robustness: Robustness, index: int, seed: int) -> np.ndarray:
    """One standard variate per dispersion for sample `index`: U(-1, 1) or N(0, 1), the first
    draw of default_rng(SeedSequence(seed, spawn_key=(index, position of d)))."""
    return variates_of(robustness, [index], seed)[0]


def variates_of(robustness: Robustness, indices, seed: int) -> np.ndarray:
    """variates() of every sample in `indices` (one row each), computed together
    (orchestrator.studies.draws: numpy's numbers, a tenth of the time)."""
    dispersions = robustness.dispersions
    return first_draws(seed, list(indices), [d.position for d in dispersions],
                       [d.distribution != "uniform" for d in dispersions])


def sample(robustness: Robustness, scenario: Scenario, design: dict, index: int, seed: int,
           drawn: np.ndarray | None = None) -> Sample:
    """Sample `index` of the Monte Carlo: the dispersed case and the values drawn.

    drawn: variates(robustness, index, seed), when the caller keeps them (they depend on
    (seed, index) only, not on the design)."""
    return Sampler(robustness, scenario, design).sample(index, seed, drawn)


class Sampler:
    """sample() for many indices of one (robustness, scenario, design): what does not depend on
    the index (each dispersion's nominal, spread and target) worked out once. The numbers are
    sample()'s: the same operations on the same values."""

    def __init__(self, robustness: Robustness, scenario: Scenario, design: dict):
        self.robustness, self.design = robustness, dict(design)
        self.plan = []
        for d in robustness.dispersions:
            nominal = nominal_si(d, scenario, self.design)
            spread = d.spread * (abs(nominal) if d.relative else d.to_si)
            if follows_design(d, self.design):
                target = "design"
            elif d.kind == "initial_state":
                target = "start"
            else:
                target = "shared" if d.applies_to == "both" else "candidate"
            self.plan.append((d.key, d.sets, d.to_si, nominal, spread, target))

    def sample(self, index: int, seed: int, drawn: np.ndarray | None = None) -> Sample:
        drawn = variates(self.robustness, index, seed) if drawn is None else drawn
        parts: dict[str, dict] = {"design": dict(self.design), "start": {}, "shared": {}, "candidate": {}}
        values = {}
        for (key, sets, to_si, nominal, spread, target), u in zip(self.plan, drawn.tolist(), strict=False):
            value = nominal + spread * u
            values[key] = value / to_si
            parts[target][sets] = value
        return Sample(index, Case(design=parts["design"], candidate=parts["candidate"], start=parts["start"],
                                  shared=parts["shared"]), values)


def second_design(robustness: Robustness, design: dict) -> dict:
    """The nominal design with each second_design move applied: x (1 + move)."""
    return {k: float(v) * (1.0 + robustness.second_design.get(k, 0.0)) for k, v in design.items()}


def degenerate(robustness: Robustness, scenario: Scenario, design: dict) -> list[str]:
    """Relative dispersions or moves with a zero nominal value: they change nothing."""
    notes = [f"robustness.dispersions.{d.key}: relative spread of a zero nominal value: no dispersion"
             for d in robustness.dispersions if d.relative and nominal_si(d, scenario, design) == 0.0]
    notes += [f"robustness.second_design.{k}: relative move of a zero nominal value: unchanged"
              for k, move in robustness.second_design.items() if move != 0 and design.get(k) == 0.0]
    return notes
