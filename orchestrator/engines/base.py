"""The one engine interface: cases (or designs) in, their scores out, wherever they run.

Every engine calls the same function on a per-process CaseEvaluator,
orchestrator.matching.cases.CaseEvaluator.evaluate_case, so this process, a
local pool and a cluster run the same code and give the same numbers.
"""

from collections.abc import Iterable, Iterator
from typing import Any

from ..matching.cases import Case, CaseResult
from ..matching.evaluation import Evaluation


class Engine:
    """Base of the serial, process-pool and Dask engines. Use as a context manager."""

    workers: int = 1

    def describe(self) -> str:
        """Where the cases run, for a progress line."""
        raise NotImplementedError

    def stream(self, items: Iterable[tuple[Any, Case]]) -> Iterator[tuple[Any, CaseResult]]:
        """(key, Case) pairs in, (key, CaseResult) pairs out (in order or as they complete)."""
        raise NotImplementedError

    def map(self, designs: list[dict]) -> list[Evaluation]:
        """Evaluations of designs under the scenario's own conditions, in order."""
        results = dict(self.stream([(i, Case(design=d)) for i, d in enumerate(designs)]))
        return [results[i].evaluation for i in range(len(designs))]

    def close(self) -> None:
        """Free the engine's evaluators, processes or cluster."""

    def __enter__(self):
        return self

    def __exit__(self, *_exc):
        self.close()
