"""Evaluation engines: map a list of designs to Evaluations.

All engines call the same function, orchestrator.evaluation.evaluate_design,
on a per-process Evaluator, so a local pool and a cluster run the same code.
"""

import multiprocessing

from .config import Scenario
from .evaluation import Evaluation, Evaluator, evaluate_design, init_worker


class SerialEngine:
    """Evaluations in this process, on one Evaluator."""

    def __init__(self, evaluator: Evaluator):
        self.evaluator = evaluator
        self.workers = 1

    def map(self, designs: list[dict]) -> list[Evaluation]:
        return [self.evaluator.evaluate(d) for d in designs]

    def close(self) -> None:
        pass


class ProcessPoolEngine:
    """A local pool of worker processes, each owning its FMU instances."""

    def __init__(self, scenario: Scenario, fmu_path, workers: int):
        context = multiprocessing.get_context("spawn")   # fresh interpreters: no shared FMU state
        self.workers = workers
        self._pool = context.Pool(workers, initializer=init_worker, initargs=(scenario, fmu_path))

    def map(self, designs: list[dict]) -> list[Evaluation]:
        return self._pool.map(evaluate_design, designs, chunksize=1)

    def close(self) -> None:
        self._pool.terminate()
        self._pool.join()
