"""The start of a fit of several experiments: one experiment at a time, then all together.

A joint fit of several flights from a start that knows nothing of the answer (the box
centre) can end in a wrong minimum: each flight's residual is a different nonlinear
function of the parameters, and their sum has valleys neither has alone. Fitting the
flights one at a time, each from the previous one's fit, follows one valley at a time:

1. rank the experiments by the information each holds at the start: the D-optimal
   criterion log det F_e over the shared free parameters (matching.information), F_e from
   forward differences (n + 1 designs, every experiment flown for each);
2. fit the least informative experiment alone (its shared and its own parameters), then
   the next one from that fit, and so on up to the most informative;
3. the joint fit starts from the last of these (studies.fit).

Least informative first, as a continuation: the flight whose residual varies least with the
parameters has the widest valley and forgives a far start; each further flight narrows it
from inside. Measured on two synthetic flights (docs/matching.md): most informative first,
the steep flight alone stopped at J 3.1e8 from the box centre and the run took 661
trajectories; least informative first, 242, to the same optimum.

The default when a scenario has several experiments and starts from the box centre
(optimization.sequential; docs/matching.md, "Starts for several flights"). A wrong minimum
that remains shows in the fit quality (matching.fit_quality): chi-square per degree of
freedom far above 1.
"""

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ..config.design import is_shared, split_free
from ..config.frozen import FrozenDict
from ..config.scenario import Scenario
from ..matching.design_space import DesignSpace
from ..matching.experiments import ExperimentSet
from ..matching.information import d_criterion
from ..matching.optimality import CHI_SQUARE_GAIN
from ..matching.optimize import Settings, optimise
from ..matching.status import RunStatus
from .fit import InformationUnavailable, jacobians

AUTO_START = "box_centre"
"""The named start after which several experiments are fitted one at a time by default."""


@dataclass(frozen=True)
class SequentialStart:
    design: dict                # where the joint fit starts
    order: tuple[str, ...]      # the experiments in the order they were fitted
    criterion: dict             # experiment -> log det F_e at the start (None: not ranked, `why`)
    fits: tuple                 # per experiment fitted: {experiment, status, J, evaluations, design}
    trajectories: int           # flights of the ranking and the fits alone
    why: str = ""               # why the file's order was kept (a flight of the ranking failed)

    def record(self) -> dict:
        """result.json's sequential_start."""
        return {"order": list(self.order), "criterion": "D-optimal: log det of each experiment's Fisher "
                "information over the shared free parameters at the start", "log_det": self.criterion,
                "fits": list(self.fits), "trajectories": self.trajectories,
                **({"order_kept": self.why} if self.why else {})}


def applies(scenario: Scenario, start) -> bool:
    """Whether the fit starts one experiment at a time: optimization.sequential, or by default
    with several experiments and the box-centre start."""
    chosen = scenario.optimization.sequential
    if chosen is not None:
        return chosen and len(scenario.experiments) > 1
    return len(scenario.experiments) > 1 and start == AUTO_START


def alone(scenario: Scenario, name: str) -> Scenario:
    """The scenario of experiment `name` only: its free parameters those it flies (the shared ones
    and its own p@name), their bounds, and the constraints on them alone."""
    optimization = scenario.optimization
    free = tuple(p for p in optimization.free if split_free(p)[1] in (None, name))
    constraints = tuple(c for c in optimization.constraints if set(c.coefficients) <= set(free))
    kept = dataclasses.replace(optimization, free=free, constraints=constraints, sequential=False,
                               bounds=FrozenDict({p: optimization.bounds[p] for p in free}))
    return dataclasses.replace(scenario, experiments=(scenario.experiment_named(name),), optimization=kept)


def ranking(scenario: Scenario, experiments: ExperimentSet, design: dict) -> tuple[dict, str]:
    """experiment -> log det F_e over the shared free parameters at `design`, or ({}, why)."""
    space = DesignSpace.for_scenario(scenario)
    shared = [i for i, p in enumerate(space.free) if is_shared(p)]
    if not shared:
        return {}, "every free parameter is one experiment's own"
    try:
        found = jacobians(scenario, experiments, space, design, scheme="forward",
                          step=scenario.optimization.finite_difference_step)
    except (InformationUnavailable, np.linalg.LinAlgError) as error:
        return {}, str(error)
    return {name: d_criterion(F[np.ix_(shared, shared)]) for name, F in found.fisher().items()}, ""


def sequential_start(scenario: Scenario, engine, design: dict, *, on_iteration=None,
                     should_stop=None) -> SequentialStart:
    """Steps 1 and 2 above from `design`, on `engine` (the fit's: it holds every experiment)."""
    space = DesignSpace.for_scenario(scenario)
    criterion, why = ranking(scenario, ExperimentSet(engine, scenario), design)
    trajectories = 0 if why else (len(space.free) + 1) * len(scenario.experiments)
    names = [e.name for e in scenario.experiments]
    order = sorted(names, key=lambda n: criterion[n]) if criterion else names     # least informative first
    options = {} if should_stop is None else {"should_stop": should_stop}
    fits, current = [], dict(design)
    for name in order:
        single = alone(scenario, name)
        result = optimise(DesignSpace.for_scenario(single), ExperimentSet(engine, single),
                          [(f"{name} alone", current)], dataclasses.replace(Settings.of(single.optimization),
                                                                            polish_gain=CHI_SQUARE_GAIN),
                          on_iteration=on_iteration, **options)     # only the next one's start: unpolished
        trajectories += result.evaluations
        fits.append({"experiment": name, "status": result.status, "J": result.best.J,
                     "evaluations": result.evaluations, "design": dict(result.best.design)})
        if math.isfinite(result.best.J):
            current.update(result.best.design)
        if result.status == RunStatus.INTERRUPTED:
            break
    return SequentialStart(current, tuple(order[:len(fits)]),
                           {n: criterion.get(n) for n in names}, tuple(fits), trajectories, why)
