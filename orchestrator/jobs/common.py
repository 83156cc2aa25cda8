"""What every job shares: the scenario's FMU and its record, the versions, the run's request and
listeners, a stop's record, and result.json's parts every job writes alike.
"""

import platform
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..builds.package import fmu_sha256
from ..builds.prepare import prepare_fmu
from ..config.parameters import FREE_PARAMETERS
from ..config.scenario import NAMED_STARTS, Scenario
from ..errors import shown
from ..matching.design_space import DesignSpace
from ..matching.optimality import OPTIMALITY_DEFINITION
from ..matching.residuals import by_channel
from ..matching.similarity import SimilarityGuess, guess_for
from ..matching.status import RunStatus
from ..paths import fmu_kind

SINGLE_EXPERIMENT = "experiment"
"""The name of a single-experiment scenario's one experiment (its YAML and result.json name none)."""


def scenario_fmu(scenario: Scenario) -> Path:
    """The scenario's FMU, built first when it is the project's own and stale."""
    return prepare_fmu(scenario.fmu, scenario.source.name)


def fmu_record(fmu: Path) -> dict:
    """Which FMU flew (native, python or a given file), its path and sha256, for result.json."""
    return {"fmu": str(fmu), "fmu_kind": fmu_kind(fmu), "fmu_sha256": fmu_sha256(fmu)}


def versions() -> dict:
    import fmpy
    import pythonfmu
    import scipy

    from .. import __version__
    return {"trajmatch": __version__, "python": platform.python_version(), "numpy": np.__version__,
            "scipy": scipy.__version__, "fmpy": fmpy.__version__, "pythonfmu": pythonfmu.__version__}


@dataclass(frozen=True)
class RunRequest:
    """What `optimize` is asked beyond its scenario (the CLI's options, the API's keywords), one
    object for both kinds of scenario; None: the scenario's optimization section decides."""

    multistart: int = 0
    seed: int = 0
    workers: int | None = None          # None: optimization.workers
    start: str | dict | None = None     # a named start or a design; None: optimization.start
    engine: str = "auto"
    scheduler: str | None = None
    robust: int = 0                     # N dispersed cases of the robust design (0: none)
    robust_k: float = 0.0
    robust_check: int | None = None
    profile: str | None = None          # a fit's profile-likelihood parameter

    def workers_of(self, scenario: Scenario) -> int:
        return scenario.optimization.workers if self.workers is None else self.workers


@dataclass(frozen=True)
class Listeners:
    """Who is told as a run goes (None: nobody): each iteration, the similarity guess, each step of
    the plan, the summary before any file is written, the flown trajectories; should_stop() is
    polled between evaluations."""

    on_iteration: Callable | None = None
    on_guess: Callable | None = None
    on_step: Callable | None = None
    on_result: Callable | None = None
    on_flown: Callable | None = None
    should_stop: Callable | None = None


def interrupted(step: str, note: str = "the best point so far is the result") -> dict:
    """result.json's status, message and stopped_during for a run a stop signal ended in `step`."""
    return {"status": RunStatus.INTERRUPTED, "stopped_during": step,
            "message": f"interrupted (stop signal) during {step}; {note}"}


def named_start_problem(start) -> str | None:
    """Why `start` is not None (the scenario's) or one of NAMED_STARTS, or None."""
    if start is None or (isinstance(start, str) and start in NAMED_STARTS):
        return None
    return f"{shown(start)}: must be {' or '.join(NAMED_STARTS)}"


def optimize_engine_kind(engine: str, workers: int, scheduler: str | None) -> str:
    """The engine of parallel gradients (auto: threads, or a pool when an FMU runs Python;
    Dask local or --scheduler); serial on one worker."""
    if engine == "dask" and (workers > 1 or scheduler):
        return "dask"
    return engine if workers > 1 else "serial"


def design_values(design: dict, scenario: Scenario) -> dict:
    """result.json's parameters: the named design parameters present and every free one."""
    names = [k for k in FREE_PARAMETERS if k in design] + [k for k in scenario.optimization.free
                                                           if k not in FREE_PARAMETERS and k in design]
    return {k: design[k] for k in names}


def optimality_record(best, scenario: Scenario) -> dict:
    """result.json's optimality: the convergence test's numbers at the best local optimum
    (orchestrator.matching.optimality)."""
    return {"measure": best.optimality, "tolerance": best.optimality_tolerance,
            "predicted_gain": best.predicted_gain, "gain_tolerance": best.gain_tolerance,
            "gain_scale": best.gain_scale, "method": best.method, "jacobian": scenario.optimization.jacobian,
            "definition": OPTIMALITY_DEFINITION}


def reference_name(reference) -> str:
    """An experiment's reference for result.json: the component, or the file's path."""
    return reference if isinstance(reference, str) else str(reference.path)


def fit_references(scenario: Scenario) -> dict:
    """result.json's reference of a fit: each experiment's reference component's design, or its
    file's path."""
    return {e.name: reference_name(e.reference) if e.from_file else scenario.design(e.reference)
            for e in scenario.experiments}


def experiment_scores(scenario: Scenario, per_experiment: dict) -> dict:
    """result.json's experiments: each one's weight, J, epsilon (and per channel), reference."""
    return {name: {"weight": scenario.experiment_named(name).weight, "J": e.J, "epsilon": e.epsilon,
                   "J_channels": by_channel(e.J_channels), "epsilon_channels": by_channel(e.epsilon_channels),
                   "reference": reference_name(scenario.experiment_named(name).reference),
                   **({} if e.ok else {"message": e.message})}
            for name, e in per_experiment.items()}


def one_component(scenario: Scenario, evaluator):
    """The evaluator of the scenario's one experiment when its reference is a component (the
    short form, or a list of one), else None."""
    if len(scenario.experiments) != 1 or scenario.experiments[0].from_file:
        return None
    return evaluator.evaluators[scenario.experiments[0].name]


def similarity_guess(scenario: Scenario, evaluator) -> SimilarityGuess | None:
    """The similarity guess from the first experiment's reference component, when every
    experiment's reference is one (a file's mass properties are unknown), else None."""
    if any(e.from_file for e in scenario.experiments):
        return None
    name = scenario.experiments[0].name
    single = scenario.for_experiment(name)
    return guess_for(single, evaluator.evaluators[name], DesignSpace.for_scenario(single))
