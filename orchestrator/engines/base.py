"""The one engine interface: cases (or designs) in, their scores out, wherever they run.

Every engine calls the same function on a per-process CaseEvaluator,
orchestrator.matching.cases.CaseEvaluator.evaluate_case, so this process, a
local pool and a cluster run the same code and give the same numbers.

Work travels in chunks (several cases to one task) and at most `window` chunks
are in flight, on every engine: a stream of a million cases holds a few
hundred in memory, whatever its length (docs/scale.md, "Chunks").
"""

import itertools
import math
from collections import deque
from collections.abc import Iterable, Iterator
from dataclasses import replace
from typing import Any

from ..matching.cases import Case, CaseResult
from ..matching.evaluation import Evaluation

TARGET_TASK_S = 0.25
"""A chunk's aim (s of flights): a task's scheduling costs ~1-3 ms on Dask (docs/scale.md), 1 %
of this; a worker's rows still reach the run folder four times a second; the run's tail, when
one worker finishes its last chunk after the others, is at most this long."""
FIRST_CHUNK = 2
"""Cases of each chunk sent before any has come back (nothing measured yet)."""
MAX_CHUNK = 1024
"""Most cases of one chunk (a chunk's cases and results are in memory at once)."""
CHUNKS_PER_WORKER = 2
"""Chunks in flight per worker: one running, one queued beside it, so no worker waits for the
driver between chunks."""


def window_for(workers: int) -> int:
    """Chunks in flight at most for `workers` workers (the bound on the stream's memory)."""
    return CHUNKS_PER_WORKER * workers + 2


def lean(result: CaseResult) -> CaseResult:
    """The result without its residual vector (r(theta), ~95 kB for the example's 9,354
    samples): a study's rows need only the scores, and the vector would be most of what a
    process pool or a cluster sends back."""
    e = result.evaluation
    if e.residual is None and e.residual_channels is None:
        return result
    return CaseResult(replace(e, residual=None, residual_channels=None), result.status)


class ChunkSizer:
    """How many cases the next chunk carries.

    fixed: that many, always (a caller's batch, e.g. a robust design's designs of one sample
    kept together). Otherwise the first chunks carry FIRST_CHUNK cases; then
    TARGET_TASK_S / (seconds per case, as the workers measured it, a running mean), within
    [1, MAX_CHUNK], and no more than half a worker's share of the cases left when the count
    is known (so the last chunks spread over the workers).
    """

    def __init__(self, workers: int, count: int | None = None, fixed: int | None = None):
        self.workers, self.left, self.fixed = max(1, workers), count, fixed
        self.seconds = 0.0
        self.cases = 0

    def next(self) -> int:
        if self.fixed:
            size = self.fixed
        elif self.cases == 0 or self.seconds <= 0:
            size = FIRST_CHUNK
        else:
            size = min(MAX_CHUNK, max(1, round(TARGET_TASK_S * self.cases / self.seconds)))
        if self.left is not None and not self.fixed:
            size = min(size, max(1, math.ceil(self.left / (2 * self.workers))))
        return size

    def sent(self, cases: int) -> None:
        if self.left is not None:
            self.left = max(0, self.left - cases)

    def observe(self, cases: int, seconds: float) -> None:
        """A chunk of `cases` took `seconds` of its worker's time."""
        self.cases += cases
        self.seconds += seconds


def in_order(items, sizer: ChunkSizer, window: int, send, collect, forget=None) -> Iterator:
    """(key, result) of (key, case) items, in their order: chunks of sizer's size go out through
    send(cases) -> handle, at most `window` in flight; collect(handle) -> (seconds, results) as
    each comes back, in order. forget(handles): those still in flight when the caller stops early."""
    items = iter(items)
    pending: deque = deque()

    def submit() -> bool:
        chunk = list(itertools.islice(items, sizer.next()))
        if chunk:
            sizer.sent(len(chunk))
            pending.append(([key for key, _case in chunk], send([case for _key, case in chunk])))
        return bool(chunk)

    try:
        while len(pending) < window and submit():
            pass
        while pending:
            keys, handle = pending.popleft()
            seconds, results = collect(handle)
            sizer.observe(len(keys), seconds)
            submit()
            yield from zip(keys, results, strict=True)
    finally:
        if forget is not None:
            forget([handle for _keys, handle in pending])


def count_of(items) -> int | None:
    """The number of items when the iterable knows it (a list), else None (a generator)."""
    return len(items) if hasattr(items, "__len__") else None


class Engine:
    """Base of the serial, thread, process-pool and Dask engines. Use as a context manager."""

    workers: int = 1

    def describe(self) -> str:
        """Where the cases run, for a progress line."""
        raise NotImplementedError

    def stream(self, items: Iterable[tuple[Any, Case]], batch: int | None = None, *, lean: bool = False,
               count: int | None = None) -> Iterator[tuple[Any, CaseResult]]:
        """(key, Case) pairs in, (key, CaseResult) pairs out (in order or as they complete).

        items may be a generator: it is read as chunks are sent, at most window_for(workers)
        chunks ahead of the results. batch: cases per chunk (default: ChunkSizer's). lean:
        results without their residual vectors (orchestrator.engines.base.lean). count: the
        number of items when `items` cannot tell (it sizes the last chunks)."""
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
