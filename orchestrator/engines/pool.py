"""A local pool of worker processes, each owning one CaseEvaluator (its own FMU instances)."""

import multiprocessing
import os

from ..config.scenario import Scenario
from ..matching.cases import CaseResult
from ..matching.experiments import case_evaluator
from ..runtime.blas import one_blas_thread_process
from ..runtime.interrupt import ignore_interrupts, signals_blocked
from .base import Engine

_WORKER: dict = {}      # this worker process's CaseEvaluator, built once by _init_worker


def _init_worker(scenario: Scenario, fmu_path) -> None:
    """Pool initializer: one BLAS thread (the worker is trajmatch's own process), then build
    its evaluator; Ctrl-C is the parent's to handle."""
    one_blas_thread_process()
    ignore_interrupts()
    _WORKER["evaluator"] = case_evaluator(scenario, fmu_path)


def _evaluate_case(item: tuple) -> tuple:
    key, case = item
    return key, _WORKER["evaluator"].evaluate_case(case)


class ProcessPoolEngine(Engine):
    """Cases spread over `workers` fresh interpreters (spawn: no shared FMU state), in order."""

    def __init__(self, scenario: Scenario, fmu_path, workers: int | None = None):
        context = multiprocessing.get_context("spawn")
        self.workers = workers or os.cpu_count() or 1
        with signals_blocked():
            self._pool = context.Pool(self.workers, initializer=_init_worker,
                                      initargs=(scenario, fmu_path))

    def describe(self) -> str:
        return f"process pool ({self.workers} workers)"

    def stream(self, items, batch: int | None = None):
        """In order; `batch` consecutive cases go to one worker together (default 1)."""
        results: list[tuple[object, CaseResult]] = self._pool.map(
            _evaluate_case, [(key, case) for key, case in items], chunksize=batch or 1)
        yield from results

    def close(self) -> None:
        self._pool.terminate()
        self._pool.join()


