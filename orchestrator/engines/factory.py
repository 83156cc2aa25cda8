"""The one way to start an engine: make_engine(kind, scenario, fmu, workers=..., scheduler=...).

The default kind, `auto`, is threads when every FMU of the scenario is
compiled code flown by the compiled stepping loop (its flights run without the
GIL), else processes (a pool for the optimisation's gradients, a local Dask
cluster for the studies). Why, measured on 2 cores: see docs/performance.md, "Measured figures".
"""

from dataclasses import dataclass
from pathlib import Path

from ..config.scenario import Scenario
from ..errors import InputError
from ..matching.cases import CaseEvaluator
from ..matching.experiments import case_evaluator
from .base import Engine

KINDS = ("auto", "serial", "threads", "pool", "dask")


@dataclass(frozen=True)
class EngineChoice:
    """Where the cases run, as the command line asked.

    kind: auto (threads, or dask when an FMU runs Python), serial (this
    process, one thread), threads (this process), pool (local processes) or
    dask (a local cluster, or the existing one at scheduler). workers:
    threads, processes of a pool or of a local cluster (None: one per core).
    """

    kind: str = "auto"
    workers: int | None = None
    scheduler: str | None = None


DEFAULT_ENGINE = EngineChoice()
"""The studies' default: threads of this process (one per core), or a local Dask
cluster when an FMU of the scenario runs Python."""


def threads_pay(scenario: Scenario, fmu: Path) -> bool:
    """Whether flights on threads overlap: the compiled loop is built and no FMU of the
    scenario (the vehicles' or a component's) runs Python."""
    from ..fmi.model_description import runs_python
    from ..fmi.stepping import loop_kind

    fmus = {Path(fmu), *(c.fmu for c in scenario.components.values() if c.fmu is not None)}
    return loop_kind() == "c" and not any(runs_python(path) for path in fmus)


def make_engine(kind: str, scenario: Scenario, fmu: Path, *, workers: int | None = None,
                scheduler: str | None = None, evaluator: CaseEvaluator | None = None,
                processes: str = "pool") -> Engine:
    """An engine of `kind`; a serial one shares `evaluator` when given. `auto`: threads when
    they pay (threads_pay), else `processes` (pool or dask)."""
    if kind == "auto":
        kind = "dask" if scheduler else "threads" if threads_pay(scenario, fmu) else processes
    if kind == "serial":
        from .serial import SerialEngine

        if evaluator is not None:
            return SerialEngine(evaluator)
        return SerialEngine(case_evaluator(scenario, fmu), owned=True)
    if kind == "threads":
        from .threads import ThreadEngine

        return ThreadEngine(scenario, fmu, workers)
    if kind == "pool":
        from .pool import ProcessPoolEngine

        return ProcessPoolEngine(scenario, fmu, workers)
    if kind == "dask":
        if not scheduler:    # the local cluster's workers: their imports overlap this process's
            from . import worker_server

            worker_server.start()
        return _dask_engine_class()(scenario, fmu, workers=workers, scheduler=scheduler)
    raise ValueError(f"engine kind {kind!r}: must be one of {', '.join(KINDS)}")


DASK_EXTRA = "pip install 'trajmatch[dask]'"
"""How to get the Dask engine: an optional extra (docs/install.md)."""


def _dask_engine_class():
    """DaskEngine; InputError (exit 2) naming the extra when Dask distributed is not installed."""
    try:
        from .dask_cluster import DaskEngine
    except ModuleNotFoundError as error:
        if (error.name or "").partition(".")[0] not in ("dask", "distributed"):
            raise
        raise InputError("environment", [
            f"the Dask engine (--engine dask, --scheduler, or auto for a study whose FMU runs Python) needs "
            f"Dask distributed, which is not installed ({error.name} is missing): {DASK_EXTRA}, or run on "
            "threads or a process pool (--engine threads|pool)"]) from None
    return DaskEngine


def open_engine(choice: EngineChoice, scenario: Scenario, fmu: Path,
                evaluator: CaseEvaluator | None = None) -> Engine:
    """make_engine for a study's EngineChoice (auto falls back to a local Dask cluster)."""
    return make_engine(choice.kind, scenario, fmu, workers=choice.workers, scheduler=choice.scheduler,
                       evaluator=evaluator, processes="dask")
