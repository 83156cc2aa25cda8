"""A local pool of worker processes, each owning one CaseEvaluator (its own FMU instances)."""

import multiprocessing
import os
import time

from ..config.scenario import Scenario
from ..matching.cases import CaseResult
from ..matching.experiments import case_evaluator
from ..runtime.blas import one_blas_thread_process
from ..runtime.interrupt import ignore_interrupts, signals_blocked
from .base import ChunkSizer, Engine, count_of, in_order, lean, window_for

_WORKER: dict = {}      # this worker process's CaseEvaluator, built once by _init_worker


def _init_worker(scenario: Scenario, fmu_path) -> None:
    """Pool initializer: one BLAS thread (the worker is trajmatch's own process), then build
    its evaluator; Ctrl-C is the parent's to handle."""
    one_blas_thread_process()
    ignore_interrupts()
    _WORKER["evaluator"] = case_evaluator(scenario, fmu_path)


def _evaluate_chunk(cases: list, lean_results: bool) -> tuple[float, list[CaseResult]]:
    """A task: the chunk's cases in order on this process's evaluator; (its seconds, results)."""
    started = time.perf_counter()
    results = [_WORKER["evaluator"].evaluate_case(case) for case in cases]
    return time.perf_counter() - started, [lean(r) for r in results] if lean_results else results


class ProcessPoolEngine(Engine):
    """Cases spread over `workers` fresh interpreters (spawn: no shared FMU state), in order."""

    def __init__(self, scenario: Scenario, fmu_path, workers: int | None = None, window: int | None = None):
        context = multiprocessing.get_context("spawn")
        self.workers = workers or os.cpu_count() or 1
        self.window = window or window_for(self.workers)
        with signals_blocked():
            self._pool = context.Pool(self.workers, initializer=_init_worker,
                                      initargs=(scenario, fmu_path))

    def describe(self) -> str:
        return f"process pool ({self.workers} workers)"

    def stream(self, items, batch: int | None = None, *, lean: bool = False, count: int | None = None):
        """In order, as the chunks come back (ChunkSizer; `batch`: cases per chunk), at most
        `window` chunks in flight."""
        sizer = ChunkSizer(self.workers, count if count is not None else count_of(items), batch)
        return in_order(items, sizer, self.window, lambda cases: self._pool.apply_async(_evaluate_chunk, (cases, lean)),
                        lambda future: future.get())

    def close(self) -> None:
        self._pool.terminate()
        self._pool.join()
