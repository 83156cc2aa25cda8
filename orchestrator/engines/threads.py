"""Cases on threads of this process, each thread with its own CaseEvaluator (FMU instances).

A trajectory is one call of the compiled stepping loop (orchestrator/fmi/stepping.py),
during which ctypes has released the GIL, so flights on two threads run at
once; what stays in Python per case (initialising the instances, scoring J)
is short. The evaluators are built one after another in the calling thread
(fmpy changes the working directory while it loads an FMU, which is not
thread-safe) and each is used by one thread at a time. Start-up costs one
evaluator per thread (extract the FMU, instantiate, fly the target: a few
ms), no new interpreter. With the python FMU the slave runs Python under the
GIL, so threads do not overlap: use processes for it.
"""

import os
import queue
import time
from concurrent.futures import Future, ThreadPoolExecutor

from ..config.scenario import Scenario
from ..matching.cases import CaseEvaluator, CaseResult
from ..matching.experiments import case_evaluator
from .base import ChunkSizer, Engine, count_of, in_order, lean, window_for


def _forget(futures: list[Future]) -> None:
    """Cancel the chunks not started, then wait for those running: no thread may still use an
    evaluator when the engine closes."""
    for future in futures:
        future.cancel()
    for future in futures:
        if not future.cancelled():
            future.exception()

class ThreadEngine(Engine):
    """Cases on `workers` threads (default one per core), results in order.

    At most `window` chunks are queued ahead of the one being returned, so a long
    run holds little; stopping the stream early drops the queued ones.
    """

    def __init__(self, scenario: Scenario, fmu_path, workers: int | None = None, window: int | None = None):
        self.workers = workers or os.cpu_count() or 1
        self.window = window or window_for(self.workers)
        self._evaluators: list[CaseEvaluator] = []
        self._idle: queue.SimpleQueue[CaseEvaluator] = queue.SimpleQueue()
        try:
            for _ in range(self.workers):
                evaluator = case_evaluator(scenario, fmu_path)
                self._evaluators.append(evaluator)
                self._idle.put(evaluator)
        except BaseException:
            self.close()
            raise
        self._executor = ThreadPoolExecutor(self.workers, thread_name_prefix="trajmatch-case")

    def describe(self) -> str:
        return f"threads ({self.workers} in this process)"

    def _evaluate(self, cases: list, lean_results: bool) -> tuple[float, list[CaseResult]]:
        """A task: consecutive cases, in order, on one idle evaluator; (its seconds, results)."""
        evaluator = self._idle.get()
        started = time.perf_counter()
        try:
            results = [self._one(evaluator, case) for case in cases]
            return time.perf_counter() - started, [lean(r) for r in results] if lean_results else results
        finally:
            self._idle.put(evaluator)

    @staticmethod
    def _one(evaluator: CaseEvaluator, case) -> CaseResult:
        try:
            return evaluator.evaluate_case(case)
        except Exception as error:      # as the other engines: a lost case, never a lost run
            return CaseResult.failure(case.design, f"thread error: {type(error).__name__}: {error}",
                                      status="error")

    def stream(self, items, batch: int | None = None, *, lean: bool = False, count: int | None = None):
        """In order. Consecutive cases make one chunk of one thread (ChunkSizer; `batch`: that
        many): fewer hand-overs between the threads, and cases that share a target (a robust
        design's designs of one sample) fly it on one evaluator."""
        sizer = ChunkSizer(self.workers, count if count is not None else count_of(items), batch)
        return in_order(items, sizer, self.window, lambda cases: self._executor.submit(self._evaluate, cases, lean),
                        lambda future: future.result(), _forget)

    def close(self) -> None:
        executor = getattr(self, "_executor", None)
        if executor is not None:
            executor.shutdown(wait=True, cancel_futures=True)
        for evaluator in self._evaluators:
            evaluator.close()
        self._evaluators.clear()
