"""Where a job's figures are drawn: in its own process, or in one standard-library worker.

Each figure is a function that writes its file itself (atomically, orchestrator.io.atomic),
its path the first argument: `figures.draw(channel_figure, out.file("channels.png"), ...)`.
The figures are cheap (fixed margins, few artists, lines decimated to their panel's pixel
columns: orchestrator.report.plots); what is left of their cost, about 1 s of CPU with
matplotlib's import, a command with a second core spends there: `Drawing(workers=1)`, a
concurrent.futures process pool of one worker (a fresh interpreter: "spawn"), which
imports matplotlib and the figure modules while the command computes, then draws what it
is given while the command writes its CSVs. The library's default, `Drawing()` and
`Figures(None)`, draws in the calling process.

A figure that fails to draw costs that figure only: the job's other figures and files are
written, and leaving the `Figures` block raises one FigureError naming every figure not
drawn and why. It is an OSError (a file that could not be written), so an output folder
keeps what was written, result.json's numbers with it (orchestrator.io.output_folder). A
worker that dies (killed, out of memory) costs time, not figures: what it was given is
drawn in the command's process; so does one that stalls (stopped, deadlocked): a figure
not back STALLED_S after the job waits for it has its worker killed, so a wait for the
figures always ends.
"""

import os
import signal
from concurrent.futures import Future, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from multiprocessing import get_context
from pathlib import Path

from ..errors import InputError, shown

INLINE_VARIABLE = "TRAJMATCH_DRAW"
"""TRAJMATCH_DRAW=inline (or 0): a command draws in its own process; 1: in a worker."""
STALLED_S = 60.0
"""A figure the job has waited for this long (one takes under 1 s) has a stalled worker
(stopped, deadlocked): the worker is killed and what it was given drawn here."""
WARM_MODULES = ("orchestrator.report.plots", "orchestrator.report.study_plots", "orchestrator.matching.residuals")
"""What the worker imports as it starts: the figure functions and their data's classes."""


def command_workers() -> int:
    """The figure workers a command keeps: as TRAJMATCH_DRAW says, else one with a second
    core to draw on (os.cpu_count), none without; InputError for a value it cannot read."""
    told = os.environ.get(INLINE_VARIABLE, "")
    wanted = told.strip().lower()
    if not wanted:
        return 1 if (os.cpu_count() or 1) >= 2 else 0
    if wanted not in ("inline", "0", "1"):
        raise InputError("environment", [f"{INLINE_VARIABLE} = {shown(told)}: expected inline, 0 or 1 "
                                         "(figure workers)"])
    return 1 if wanted == "1" else 0


class FigureError(OSError):
    """Figures that could not be drawn: filename the first, strerror every one and why."""

    def __init__(self, failures: list[tuple[str, BaseException]]):
        reasons = "; ".join(f"{Path(name).name}: {type(error).__name__}: {error}" for name, error in failures)
        super().__init__(None, f"not drawn ({reasons})", failures[0][0])
        self.failures = failures

    def __str__(self) -> str:
        return f"{self.filename}: {self.strerror}"


def _warm_up(modules: tuple[str, ...]) -> None:
    """The worker's start: leave Ctrl-C to the command (it finishes what it writes), import
    `modules` and draw one text (fonts, Agg) before the first figure needs them. It ends
    without the interpreter's teardown (0.15 s with matplotlib loaded): its files are
    written whole and its replies sent by then."""
    import atexit
    import importlib

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    atexit.register(os._exit, 0)
    for name in modules:
        importlib.import_module(name)
    from .figure import blank_figure

    figure = blank_figure(1.0, 1.0, layout=None)
    figure.text(0.5, 0.5, "J (m/s) 0123456789", fontsize=9)
    figure.canvas.draw()


class Drawing:
    """A command's figure worker (workers=1) or none (0, the default: each figure drawn
    when asked for, here). The worker starts at once and warms up (_warm_up)."""

    def __init__(self, workers: int = 0, modules: tuple[str, ...] = WARM_MODULES, stalled_after: float = STALLED_S):
        self._pool: ProcessPoolExecutor | None = None
        self.stalled_after = stalled_after
        if workers:
            self._pool = ProcessPoolExecutor(max_workers=1, mp_context=get_context("spawn"))
            self._pid = self._pool.submit(os.getpid)
            self._pool.submit(_warm_up, modules)

    def error_of(self, future: Future) -> BaseException | None:
        """The figure's error (None: drawn), waiting at most stalled_after; a worker that has
        not drawn it by then is killed (the future then says BrokenProcessPool)."""
        try:
            return future.exception(timeout=self.stalled_after)
        except TimeoutError:
            try:
                os.kill(self._pid.result(timeout=0), signal.SIGKILL)
            except (TimeoutError, OSError):     # never started, or gone already
                pass
            return future.exception()

    def submit(self, function, *args, **kwargs) -> Future:
        """function(*args, **kwargs) in the worker, or now, here, without one (or once it is lost)."""
        if self._pool is not None:
            try:
                return self._pool.submit(function, *args, **kwargs)
            except BrokenProcessPool:
                self._pool = None
        return _run_here(function, args, kwargs)

    def close(self) -> None:
        """End the worker once what it was given is done."""
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None

    def __enter__(self):
        return self

    def __exit__(self, *_) -> None:
        self.close()


def _run_here(function, args, kwargs) -> Future:
    future: Future = Future()
    try:
        future.set_result(function(*args, **kwargs))
    except Exception as error:
        future.set_exception(error)
    return future


class Figures:
    """One job's figures on a Drawing (None: drawn here), all waited for on leaving the
    block; the failures raised then (FigureError), after the block's other work."""

    def __init__(self, drawing: Drawing | None = None):
        self.drawing = drawing or Drawing()
        self._asked: list[tuple[Future, object, tuple, dict]] = []

    def draw(self, function, *args, **kwargs) -> None:
        """Draw function(*args, **kwargs) (args[0]: the figure's file, named if it fails)."""
        self._asked.append((self.drawing.submit(function, *args, **kwargs), function, args, kwargs))

    def wait(self) -> None:
        """Wait for every figure asked for so far (drawing here those of a lost worker);
        raise a FigureError for those that failed."""
        asked, self._asked = self._asked, []
        failures = []
        for future, function, args, kwargs in asked:
            if isinstance(self.drawing.error_of(future), BrokenProcessPool):
                future = _run_here(function, args, kwargs)
            error = future.exception()
            if error is not None:
                name = args[0] if args and isinstance(args[0], (str, Path)) else getattr(function, "__name__", "?")
                failures.append((str(name), error))
        if failures:
            raise FigureError(failures) from failures[0][1]

    def __enter__(self):
        return self

    def __exit__(self, kind, error, trace) -> None:
        if kind is None:
            self.wait()
            return
        try:                    # already failing: wait (no worker may still write), keep that error
            self.wait()
        except FigureError:
            pass
