"""Progress of long work, for the command line and the API.

A job tells its progress through its callbacks (on_iteration, on_step, on_start, on_point);
the adapters here (IterationProgress, PointProgress) turn them into ProgressEvents and hand
them to one sink: a tqdm bar when the stream is a terminal (Bar), plain lines otherwise
(Lines: no carriage return, each a complete sentence; a line once a tenth of the work or
LINE_EVERY_S seconds have passed since the last, and for a new stage and the last state), a
caller's function (Callback), or nothing (Silent, the API's default). A step message ("identifiability at the
optimum (8 more flights)") is always a line of its own, above a bar, never inside it.

Loggers are named under "trajmatch" (`logging.getLogger("trajmatch.<module>")`); the library
never configures logging: the CLI's main puts its own handler on the "trajmatch" logger.
Nothing here computes; it imports tqdm only when a bar is drawn.
"""

from __future__ import annotations

import logging
import sys
import time
from dataclasses import dataclass
from typing import Any, Callable

log = logging.getLogger("trajmatch.progress")

LINE_EVERY_S = 5.0
"""Plain lines: the next line once this long (s) has passed since the last, with progress..."""
LINE_EVERY_FRACTION = 0.1
"""... or once this fraction of the total has been done since it."""


@dataclass(frozen=True)
class ProgressEvent:
    """What a progress sink is told: a count (done of total) or, with `step`, a step message."""

    task: str                 # the command: "optimize", "surface", "robustness", "aero generate", "build"
    done: int                 # units finished (iterations, points, tables); never decreases
    total: int | None         # units expected (for optimize: max_iterations per start, an estimate)
    elapsed_s: float          # since the task started (s)
    stage: str = ""           # the part under way, e.g. "SLSQP [spread 1]"
    detail: str = ""          # e.g. "iteration 3/20, J 5.31e+05, 24 evaluations"
    step: str = ""            # a step message (done unchanged)

    def __str__(self) -> str:
        """The event as one sentence: "optimize: SLSQP [similarity], iteration 12/60, J 5.3e+05,
        48 evaluations, 3.1 s"; a step: "optimize: identifiability at the optimum (...)"."""
        if self.step:
            return f"{self.task}: {self.step}"
        count = f"{self.done}/{self.total}" if self.total else f"{self.done}"
        parts = [p for p in (self.stage, self.detail or count) if p]
        return f"{self.task}: {', '.join(parts)}, {self.elapsed_s:.1f} s"


def write_line(stream, text: str) -> None:
    """Write one line to `stream`, above any tqdm bar drawn on it (which stays whole)."""
    tqdm_module = sys.modules.get("tqdm")
    if tqdm_module is not None and getattr(tqdm_module.tqdm, "_instances", None):
        tqdm_module.tqdm.write(text, file=stream)
    else:
        stream.write(text + "\n")
    stream.flush()


class Silent:
    """No progress (the API's default, the CLI's -q)."""

    def __call__(self, event: ProgressEvent) -> None:
        pass

    def close(self) -> None:
        pass


class Callback:
    """A caller's function, told every event as it happens."""

    def __init__(self, function: Callable[[ProgressEvent], Any]):
        self.function = function

    def __call__(self, event: ProgressEvent) -> None:
        self.function(event)

    def close(self) -> None:
        pass


class Lines:
    """Plain lines on a stream that is not a terminal (a file, a pipe), no carriage return: the
    first count, then a line once `every_fraction` of the total or `every_s` seconds (with
    progress) have passed since the last, at once for a new stage and the last unit, and at
    close the last state if it was not shown; every step message, after the last state reached
    before it (so a step never reads as if it came before the counts that preceded it)."""

    def __init__(self, stream=None, every_s: float = LINE_EVERY_S, every_fraction: float = LINE_EVERY_FRACTION):
        self.stream = stream if stream is not None else sys.stderr
        self.every_s, self.every_fraction = every_s, every_fraction
        self.shown: ProgressEvent | None = None
        self.shown_at = 0.0
        self.pending: ProgressEvent | None = None

    def __call__(self, event: ProgressEvent) -> None:
        if event.step:
            self.close()                    # the state reached before the step, then the step
            self._write(event)
            return
        if self._due(event):
            self._write(event)
            self.shown, self.shown_at, self.pending = event, time.monotonic(), None
        else:
            self.pending = event

    def _due(self, event: ProgressEvent) -> bool:
        last = self.shown
        if last is None or event.stage != last.stage or event.task != last.task:
            return True
        if event.total and event.done >= event.total > last.done:
            return True
        if event.total and event.done - last.done >= self.every_fraction * event.total:
            return True
        return time.monotonic() - self.shown_at >= self.every_s and event.done != last.done

    def _write(self, event: ProgressEvent) -> None:
        write_line(self.stream, str(event))

    def close(self) -> None:
        if self.pending is not None:
            self._write(self.pending)
            self.shown, self.pending = self.pending, None


class Bar:
    """A tqdm bar on a terminal, made at the first count (so whatever is printed before it
    stays above it); step messages are lines above it."""

    def __init__(self, stream=None, unit: str = "it"):
        self.stream = stream if stream is not None else sys.stderr
        self.unit = unit
        self.bar: Any = None

    def __call__(self, event: ProgressEvent) -> None:
        if event.step:
            write_line(self.stream, str(event))
            return
        description = f"{event.task} {event.stage}".strip()
        if self.bar is None:
            from tqdm import tqdm

            self.bar = tqdm(total=event.total, desc=description, unit=self.unit, file=self.stream,
                            dynamic_ncols=True, initial=max(event.done - 1, 0))   # --resume: the done
        bar = self.bar
        bar.set_description_str(description, refresh=False)
        bar.set_postfix_str(event.detail, refresh=False)
        if event.total is not None and bar.total != event.total:
            bar.total = event.total
        if event.done > bar.n:
            bar.update(event.done - bar.n)
        else:
            bar.refresh()

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None


def progress_problem(progress) -> str | None:
    """Why `progress` is not an API progress argument (None or a bool, or a callable), or None."""
    if progress is None or isinstance(progress, bool) or callable(progress):
        return None
    return f"progress {progress!r}: must be True, False, None or a function of one ProgressEvent"


def sink_for(progress, stream=None, unit: str = "it"):
    """The sink of an API `progress` argument: None or False nothing; True a bar on `stream`
    (standard error) when it is a terminal, plain lines otherwise; a function: called with
    each ProgressEvent."""
    if progress is None or progress is False:
        return Silent()
    if progress is True:
        stream = stream if stream is not None else sys.stderr
        return Bar(stream, unit) if _is_terminal(stream) else Lines(stream)
    return Callback(progress)


def _is_terminal(stream) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):        # no isatty, or a closed stream
        return False


class Tracker:
    """One task's progress: counts and steps told to a sink as ProgressEvents."""

    def __init__(self, task: str, total: int | None, sink):
        self.task, self.total, self.sink = task, total, sink
        self.started = time.monotonic()
        self.done = 0

    def update(self, done: int | None = None, *, stage: str = "", detail: str = "") -> None:
        """`done` units finished (default: one more than before)."""
        self.done = max(self.done, self.done + 1 if done is None else done)
        self.sink(ProgressEvent(self.task, self.done, self.total, time.monotonic() - self.started,
                                stage, detail))

    def step(self, text: str) -> None:
        """A step message, a line of its own."""
        self.sink(ProgressEvent(self.task, self.done, self.total, time.monotonic() - self.started, step=text))

    def close(self) -> None:
        self.sink.close()


class IterationProgress:
    """optimize_job's on_iteration and on_step for a Tracker: done counts the
    solver's iterations over every start and stage (a start's iteration 0 is its start)."""

    def __init__(self, tracker: Tracker, method: str, max_iterations: int):
        self.tracker, self.method, self.max_iterations = tracker, method, max_iterations
        self.iterations = 0

    def on_iteration(self, entry) -> None:
        """entry: an orchestrator.matching.optimize.IterationRecord."""
        if entry.iteration > 0:
            self.iterations += 1
        stage = f"{self.method} [{entry.start}]"
        limit = f"/{self.max_iterations}" if entry.iteration <= self.max_iterations else ""
        log.debug("%s: %s iteration %d: J %.6g, %s, %d evaluations", self.tracker.task, stage, entry.iteration,
                  entry.J, ", ".join(f"{k}={v:.6g}" for k, v in entry.design.items()), entry.evaluations)
        self.tracker.update(self.iterations, stage=stage,
                            detail=f"iteration {entry.iteration}{limit}, J {entry.J:.4g}, "
                                   f"{entry.evaluations} evaluation{'' if entry.evaluations == 1 else 's'}")

    def on_step(self, text: str) -> None:
        self.tracker.step(text)


class PointProgress:
    """surface_job's and robustness_job's on_start and on_point for a Tracker: done counts the
    points in the run folder (those of an earlier run too, with --resume). Each update says
    the failures so far, the rate of this run's points and the time left at that rate. At
    scale the tracker is told at most every EVERY_S seconds or thousandth of the total (and
    of the last point), so a million points cost the driver a few thousand updates."""

    EVERY_S = 0.2

    def __init__(self, tracker: Tracker, unit: str = "point"):
        self.tracker, self.unit = tracker, unit
        self.best = float("inf")
        self.started = time.monotonic()
        self.told_at, self.told = 0.0, 0

    def on_start(self, engine, counts) -> None:
        """counts: an orchestrator.studies.points.RunCounts."""
        self.tracker.total = counts.total
        self.tracker.step(f"{engine.describe()}: {counts.total - counts.already} of {counts.total} "
                          f"{self.unit}s to compute")
        self.tracker.done = counts.already
        self.started = time.monotonic()

    def on_point(self, key, result, counts) -> None:
        if result.status == "ok":
            self.best = min(self.best, result.evaluation.J)
        done = counts.already + counts.computed
        now = time.monotonic()
        if (done < counts.total and now - self.told_at < self.EVERY_S
                and done - self.told < counts.total / 1000):
            return
        self.told_at, self.told = now, done
        log.debug("%s: %s %s: %s", self.tracker.task, self.unit, key, result.status)
        self.tracker.update(done, detail=f"{self.unit} {done}/{counts.total}, {counts.failed} failed, "
                                         f"{counts.errors} lost, best J {self.best:.4g}"
                                         + rate_text(counts.computed, now - self.started,
                                                     counts.total - done, self.unit))


def rate_text(computed: int, elapsed_s: float, left: int, unit: str) -> str:
    """", 512 points/s, 3 min 20 s left" (nothing until there is a rate)."""
    if computed < 2 or elapsed_s <= 0:
        return ""
    rate = computed / elapsed_s
    text = f", {rate:.3g} {unit}s/s"
    return text + (f", {duration_text(left / rate)} left" if left else "")


def duration_text(seconds: float) -> str:
    """A duration for people: "45 s", "3 min 20 s", "2 h 05 min"."""
    seconds = int(round(seconds))
    if seconds < 60:
        return f"{seconds} s"
    if seconds < 3600:
        return f"{seconds // 60} min {seconds % 60:02d} s"
    return f"{seconds // 3600} h {seconds % 3600 // 60:02d} min"
