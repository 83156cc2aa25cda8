"""Figures drawn beside the computation, in worker processes.

A command that will draw starts its `Drawing` as soon as its input is checked, with
one worker per idle core (idle_workers: the cores less the command's own and the
load average, at most two; none on a busy machine). Each worker (`python -m
orchestrator.report.drawing`, a fresh interpreter, at a lower priority) imports
matplotlib and draws a warm-up figure while the command imports and computes.
Then the command submits its figures, which the workers draw while the command
writes its CSVs. With no worker, `Drawing(workers=0)` or TRAJMATCH_DRAW=inline,
each task runs in the calling process when it is submitted. That is also the
library's path: jobs called from Python draw inline unless given a Drawing.

A task is a module-level function with picklable arguments (numpy arrays, dataclasses,
paths) that writes its file itself (atomically, orchestrator.io.atomic). `Figures`
(one per job) waits for its tasks before the job writes report.html, which inlines
the PNGs, or commits the output folder, and raises the first error a task raised.
A worker that dies (killed, out of memory) costs time, not output: its tasks are run
again in the command's own process. Workers ignore SIGINT (the command records an
interruption itself and finishes what it writes) and end when their input closes,
so they never outlive the command.

Protocol: frames (an 8-byte length, then a pickle) on the worker's stdin, (function,
args, kwargs), and on a private copy of its stdout, (ok, value or exception). A frame
is read whole before it is unpickled, so one that cannot be rebuilt (an exception
class that cannot be made from its args) fails its task and no other. The worker's
fd 1 is pointed at stderr, so nothing a task prints can corrupt a reply.
"""

import os
import pickle
import queue
import signal
import subprocess
import sys
import threading
from concurrent.futures import Future
from pathlib import Path

from ..errors import InputError

INLINE_VARIABLE = "TRAJMATCH_DRAW"
"""TRAJMATCH_DRAW=inline: draw in the command's own process (no workers); =N: N workers."""
MOST_WORKERS = 2
"""At most two tasks at once: a run draws three or four figures, the largest half the work."""
NICENESS = 10
"""The workers' priority below the command's: their start-up (imports, warm-up) takes the
cores the command's own computing leaves idle, never the other way round."""


class WorkerLost(RuntimeError):
    """The worker process running a task ended before replying."""


def _write_frame(stream, data: bytes) -> None:
    stream.write(len(data).to_bytes(8, "little") + data)
    stream.flush()


def _read_frame(stream) -> bytes:
    """One whole frame's pickle; EOFError when the stream ends first."""
    header = stream.read(8)
    if len(header) < 8:
        raise EOFError("the stream ended")
    size = int.from_bytes(header, "little")
    data = stream.read(size)
    if len(data) < size:
        raise EOFError("the stream ended inside a frame")
    return data


class _Task:
    __slots__ = ("function", "args", "kwargs", "future")

    def __init__(self, function, args, kwargs):
        self.function, self.args, self.kwargs = function, args, kwargs
        self.future: Future = Future()

    def run_here(self) -> None:
        """Run the task in this process, into its future."""
        try:
            self.future.set_result(self.function(*self.args, **self.kwargs))
        except Exception as error:
            self.future.set_exception(error)


def _search_path() -> str:
    """PYTHONPATH for a worker: where this process finds orchestrator and rv6dof first."""
    import rv6dof

    roots = [str(Path(__file__).resolve().parents[2]), str(Path(rv6dof.__file__).resolve().parents[1])]
    return os.pathsep.join(dict.fromkeys(roots + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]))


class _Worker:
    """One worker process and the thread that feeds it tasks from the shared queue."""

    def __init__(self, tasks: "queue.SimpleQueue[_Task | None]", lock: threading.Lock, preload: tuple[str, ...]):
        self.tasks, self.lock, self.alive = tasks, lock, True
        # its own process group: a Ctrl-C at the terminal (or to the command's group) is the
        # command's to handle, and cannot kill a worker before it has set SIGINT aside
        self.process = subprocess.Popen([sys.executable, "-m", "orchestrator.report.drawing", *preload],
                                        stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                        env={**os.environ, "PYTHONPATH": _search_path()},
                                        process_group=0 if os.name == "posix" else None)
        self.thread = threading.Thread(target=self._serve, name="trajmatch-drawing", daemon=True)
        self.thread.start()

    def _serve(self) -> None:
        assert self.process.stdin is not None and self.process.stdout is not None
        while (task := self.tasks.get()) is not None:
            try:
                request = pickle.dumps((task.function, task.args, task.kwargs), protocol=pickle.HIGHEST_PROTOCOL)
            except Exception as error:      # the task's arguments cannot be sent
                task.future.set_exception(error)
                continue
            try:
                _write_frame(self.process.stdin, request)
                reply = _read_frame(self.process.stdout)
            except (OSError, EOFError) as error:
                task.future.set_exception(WorkerLost(f"figure worker {self.process.pid} ended "
                                                     f"({type(error).__name__}: {error})"))
                self._fail_rest()
                return
            try:
                ok, value = pickle.loads(reply)
            except Exception as error:      # a reply read whole that cannot be rebuilt here
                task.future.set_exception(RuntimeError(f"a figure worker's reply could not be read: "
                                                       f"{type(error).__name__}: {error}"))
                continue
            if ok:
                task.future.set_result(value)
            else:
                task.future.set_exception(value)

    def _fail_rest(self) -> None:
        """This worker is gone: hand every queued task back as lost (Figures runs them here).
        Under the lock, so no task is queued for workers that are all gone (Drawing.submit)."""
        with self.lock:
            self.alive = False
            self._drain()

    def _drain(self) -> None:
        while True:
            try:
                task = self.tasks.get_nowait()
            except queue.Empty:
                return
            if task is None:            # another worker's stop: leave it for that worker
                self.tasks.put(None)
                return
            task.future.set_exception(WorkerLost("figure worker ended before this task started"))

    def close(self) -> None:
        self.process.kill()     # nothing in flight (Figures waited), or the job failed
        if self.process.stdin is not None:
            try:
                self.process.stdin.close()
            except OSError:
                pass
        self.thread.join()
        self.process.wait()
        if self.process.stdout is not None:
            self.process.stdout.close()


def cpu_ticks(path: str = "/proc/stat") -> tuple[int, int] | None:
    """(idle, total) clock ticks of all cores so far (Linux /proc/stat: idle + iowait, and
    user to steal); None where there is no such file."""
    try:
        with open(path) as handle:
            fields = handle.readline().split()
    except OSError:
        return None
    if len(fields) < 9 or fields[0] != "cpu":
        return None
    ticks = [int(v) for v in fields[1:9]]
    return ticks[3] + ticks[4], sum(ticks)


SINCE_IMPORT = cpu_ticks()
"""The ticks when a command imported this module (the start of its input checks)."""
MIN_TICKS = 20
"""Fewer ticks than this between two readings (0.1 s on two cores) say too little."""


def idle_cores_between(first: tuple[int, int] | None, last: tuple[int, int] | None,
                       cores: int) -> float | None:
    """Cores left idle between two cpu_ticks readings (the command's own work counts as
    busy); None when a reading is missing or the interval too short."""
    if first is None or last is None or last[1] - first[1] < MIN_TICKS:
        return None
    return cores * (last[0] - first[0]) / (last[1] - first[1])


def idle_workers(cores: int | None = None, load: float | None = None) -> int:
    """One worker per core left idle, at most MOST_WORKERS. Idle: measured from /proc/stat
    since the command imported this module (while it read and checked its input), else
    the cores less the command's own and the 1-minute load average (which lags). A worker
    pays 0.5 s of CPU for its interpreter and matplotlib; on a core that is not idle it
    only slows the command."""
    cores = (os.cpu_count() or 1) if cores is None else cores
    idle = None if load is not None else idle_cores_between(SINCE_IMPORT, cpu_ticks(), cores)
    if idle is None:
        if load is None:
            try:
                load = os.getloadavg()[0]
            except (OSError, AttributeError):
                load = 0.0
        idle = cores - 1 - load
    return max(0, min(MOST_WORKERS, int(idle + 0.5)))


def workers_wanted() -> int:
    """The workers a command's Drawing starts: TRAJMATCH_DRAW (inline = 0, or a count of 0
    to 4), else idle_workers(); InputError for any other value."""
    wanted = os.environ.get(INLINE_VARIABLE, "").strip().lower()
    if not wanted:
        return idle_workers()
    if wanted == "inline":
        return 0
    if wanted not in ("0", "1", "2", "3", "4"):
        raise InputError("environment", [f"{INLINE_VARIABLE} = {wanted!r}: expected inline or a number of "
                                         "figure workers, 0 to 4"])
    return int(wanted)


class Drawing:
    """Where a command's figures and output files are written: `workers` processes (0: here)."""

    def __init__(self, workers: int | None = None, preload: tuple[str, ...] = ()):
        """preload: modules the workers import while they wait (those whose classes the
        tasks' arguments are, so unpickling a task imports nothing)."""
        workers = workers_wanted() if workers is None else workers
        self._tasks: queue.SimpleQueue[_Task | None] = queue.SimpleQueue()
        self._lock = threading.Lock()
        self._workers = [_Worker(self._tasks, self._lock, preload) for _ in range(workers)]

    def submit(self, function, *args, **kwargs) -> _Task:
        """function(*args, **kwargs) in a worker (or now, here, when none is left); the task."""
        task = _Task(function, args, kwargs)
        with self._lock:
            queued = any(worker.alive for worker in self._workers)
            if queued:
                self._tasks.put(task)
        if not queued:
            task.run_here()
        return task

    def close(self) -> None:
        """End the workers at once: their tasks were waited for (Figures) or are not wanted (a
        failed job), and an interpreter holding matplotlib takes 0.3 s to exit by itself."""
        for _ in self._workers:
            self._tasks.put(None)
        for worker in self._workers:
            worker.close()
        self._workers = []

    def __enter__(self):
        return self

    def __exit__(self, kind, error, trace) -> None:
        self.close()


class Figures:
    """One job's tasks on a Drawing, all waited for on leaving the block."""

    def __init__(self, drawing: Drawing | None):
        self.drawing = drawing or Drawing(workers=0)
        self._tasks: list[_Task] = []

    def draw(self, function, *args, **kwargs) -> None:
        self._tasks.append(self.drawing.submit(function, *args, **kwargs))

    def wait(self) -> None:
        """Wait for every task submitted so far (running a lost worker's here); raise the
        first task's error."""
        tasks, self._tasks = self._tasks, []
        errors: list[BaseException] = []
        for task in tasks:
            if isinstance(task.future.exception(), WorkerLost):
                task.future = Future()
                task.run_here()
            error = task.future.exception()
            if error is not None:
                errors.append(error)
        if errors:
            raise errors[0]

    def __enter__(self):
        return self

    def __exit__(self, kind, error, trace) -> None:
        if kind is None:
            self.wait()
            return
        try:                    # already failing: wait (no worker may still write), keep that error
            self.wait()
        except Exception:
            pass


def warm_up(preload=()) -> None:
    """A worker's start: import the figure modules and `preload`, and draw once (fonts,
    mathtext, Agg)."""
    import importlib

    for name in preload:
        importlib.import_module(name)
    from . import plots, study_plots  # noqa: F401  (imported here, off the command's path)
    from .figure import blank_figure

    figure = blank_figure(1.0, 1.0, layout=None)
    figure.text(0.5, 0.5, r"J $\sum_i W_i \int (x_i - \tilde{x}_i)^2\,dt$ (m/s) 0123456789", fontsize=9)
    figure.canvas.draw()


def serve() -> None:
    """The worker's loop (python -m orchestrator.report.drawing): tasks in, replies out."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if hasattr(os, "nice"):
        os.nice(NICENESS)
    replies = os.fdopen(os.dup(1), "wb")
    os.dup2(2, 1)
    requests = sys.stdin.buffer
    warm_up(sys.argv[1:])
    while True:
        try:
            request = _read_frame(requests)
        except EOFError:
            return
        try:
            function, args, kwargs = pickle.loads(request)
            reply = (True, function(*args, **kwargs))
        except Exception as error:
            reply = (False, error)
        try:
            data = pickle.dumps(reply, protocol=pickle.HIGHEST_PROTOCOL)
        except Exception as error:      # an unpicklable result or exception: say what it was
            data = pickle.dumps((False, RuntimeError(f"{type(error).__name__}: {error}")))
        _write_frame(replies, data)


if __name__ == "__main__":
    serve()
