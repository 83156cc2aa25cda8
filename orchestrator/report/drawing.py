"""Figures drawn beside the computation, in worker processes.

A command that will draw starts its `Drawing` early: `simulate` and `optimize` as
they begin, the studies once their input is checked. A worker (`python -m
orchestrator.report.drawing`, a fresh interpreter, at a lower priority) imports
matplotlib and draws a warm-up figure while the command reads its input, imports
and computes. Once the input is read, `Drawing.prepare` settles how many workers
to keep (idle_workers: one per core left idle since the command began, the first
worker's own CPU counted idle, at most two; none on a busy machine) and what each
makes ahead (plots.prepare_run_figures: the run's figures without their data). On
Linux the first worker then forks the others from itself (FORKS_WORKERS): they start
warm and prepared, for no start-up of their own. Then the command submits its
figures, the largest first (the first worker's), which the workers draw while the
command writes its CSVs. With no worker, `Drawing(workers=0)` or TRAJMATCH_DRAW=inline,
each task runs in the calling process when it is submitted. That is also the
library's path: jobs called from Python draw inline unless given a Drawing.

A task is a module-level function with picklable arguments (numpy arrays, dataclasses,
paths) that writes its file itself (atomically, orchestrator.io.atomic). `Figures`
(one per job) waits for its tasks before the job writes report.html, which inlines
the PNGs, or commits the output folder, and raises the first error a task raised.
A worker that dies (killed, out of memory) costs time, not output: its tasks are run
again in the command's own process. So are those of a worker that stalls (stopped,
deadlocked): one that has not answered a task STALLED_S after it was sent is killed
with its process group (the first worker and those it forked), so a wait for figures
always ends, and a stop signal the command recorded meanwhile is honoured after it.
Workers ignore SIGINT (the command records an interruption itself and finishes what
it writes) and end when their input closes, so they never outlive the command; one
whose command was killed finishes its task (its file whole) and ends quietly at the
reply it cannot send. A forked worker is its first worker's child: that one ends
them (and waits for them) when its input closes or on SIGTERM. A worker's TMPDIR is
a folder of its Drawing's, removed at close: a worker ends by SIGKILL or os._exit,
which skip the removal of what matplotlib puts there (its config folder, when the
home's cannot be written).

Protocol: frames (an 8-byte length, then a pickle) on the worker's stdin: first
(forks, preparations), then (function, args, kwargs) per task; on a private copy of
its stdout, (ok, value or exception) per task. A forked worker's two pipes are passed
to the first worker as `--channel=IN,OUT` file descriptors. A frame
is read whole before it is unpickled, so one that cannot be rebuilt (an exception
class that cannot be made from its args) fails its task and no other. The worker's
fd 1 is pointed at stderr, so nothing a task prints can corrupt a reply.
"""

import os
import pickle
import queue
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
from concurrent.futures import Future
from pathlib import Path

from ..errors import InputError, shown

INLINE_VARIABLE = "TRAJMATCH_DRAW"
"""TRAJMATCH_DRAW=inline: draw in the command's own process (no workers); =N: N workers."""
MOST_WORKERS = 2
"""At most two tasks at once: a run draws three or four figures, the largest half the work."""
FORKS_WORKERS = sys.platform.startswith("linux")
"""Workers after the first are forked from it once it is warm (Linux: fork after importing
matplotlib with the Agg canvas is safe there; macOS's system libraries and Windows have
no such fork, so each worker is its own interpreter)."""
CHANNEL_OPTION = "--channel="
"""`python -m orchestrator.report.drawing --channel=IN,OUT ...`: a forked worker's pipes."""
FORKED_NICENESS = 5
"""A forked worker's priority below the first worker's: when both draw on a core the
command's own writing leaves, the first one, which has the largest figure, goes first."""
NICENESS = 10
"""The workers' priority below the command's: their start-up (imports, warm-up) takes the
cores the command's own computing leaves idle, never the other way round."""
STALLED_S = 30.0
"""A worker that has not answered a task this long after it was sent (a figure takes under
1 s, a worker's start-up 1 s) is stalled (stopped, deadlocked): it is killed and its tasks
run in the command (Drawing's stalled_after)."""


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


class _Channel:
    """One worker's pipes and the thread that feeds it tasks from the shared queue. A channel
    given `after` takes no task before that event (its worker is the forked, lower-priority
    one, and the first task, the largest figure, is the first worker's)."""

    def __init__(self, tasks: "queue.SimpleQueue[_Task | None]", lock: threading.Lock, to_worker, from_worker,
                 first_taken: threading.Event, kill, stalled_after: float, after: bool = False):
        self.tasks, self.lock, self.alive = tasks, lock, True
        self.to_worker, self.from_worker = to_worker, from_worker
        self.kill, self.stalled_after = kill, stalled_after
        self.first_taken, self.after = first_taken, after
        self.thread = threading.Thread(target=self._serve, name="trajmatch-drawing", daemon=True)
        self.thread.start()

    def _next(self) -> "_Task | None":
        if self.after:
            self.first_taken.wait()
            return self.tasks.get()
        try:
            return self.tasks.get()
        finally:
            self.first_taken.set()

    def _serve(self) -> None:
        try:
            self._serve_tasks()
        finally:                        # gone: the other channels need not wait for it
            self.first_taken.set()

    def _serve_tasks(self) -> None:
        while (task := self._next()) is not None:
            try:
                request = pickle.dumps((task.function, task.args, task.kwargs), protocol=pickle.HIGHEST_PROTOCOL)
            except Exception as error:      # the task's arguments cannot be sent
                task.future.set_exception(error)
                continue
            stalled = threading.Timer(self.stalled_after, self.kill)    # killed, its pipes end here
            stalled.daemon = True
            stalled.start()
            try:
                _write_frame(self.to_worker, request)
                reply = _read_frame(self.from_worker)
            except (OSError, EOFError) as error:
                task.future.set_exception(WorkerLost(f"a figure worker ended ({type(error).__name__}: {error})"))
                self._fail_rest()
                return
            finally:
                stalled.cancel()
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

    def close_input(self) -> None:
        try:
            self.to_worker.close()
        except OSError:
            pass

    def close(self) -> None:
        self.thread.join()
        self.from_worker.close()


class _Worker:
    """One worker process: a worker itself, and on Linux up to `spare` more it forks from
    itself once prepared (Linux)."""

    def __init__(self, tasks: "queue.SimpleQueue[_Task | None]", lock: threading.Lock, preload: tuple[str, ...],
                 env: dict[str, str], stalled_after: float, spare: int = 0):
        self.tasks, self.lock, self.prepared, self.stalled_after = tasks, lock, False, stalled_after
        pipes = [(os.pipe(), os.pipe()) for _ in range(spare)]      # (tasks r, w), (replies r, w)
        theirs = [fd for (task_in, _), (_, reply_out) in pipes for fd in (task_in, reply_out)]
        options = [f"{CHANNEL_OPTION}{task_in},{reply_out}" for (task_in, _), (_, reply_out) in pipes]
        self._spare = [(task_out, reply_in) for (_, task_out), (reply_in, _) in pipes]
        # its own process group: a Ctrl-C at the terminal (or to the command's group) is the
        # command's to handle, and cannot kill a worker before it has set SIGINT aside
        try:
            self.process = subprocess.Popen([sys.executable, "-m", "orchestrator.report.drawing", *options, *preload],
                                            stdin=subprocess.PIPE, stdout=subprocess.PIPE, pass_fds=theirs,
                                            env=env, process_group=0 if os.name == "posix" else None)
        finally:
            for fd in theirs:
                os.close(fd)
        self.first_taken = threading.Event()
        self.channels = [_Channel(tasks, lock, self.process.stdin, self.process.stdout, self.first_taken, self.kill,
                                  stalled_after)]

    def prepare(self, calls, forks: int = 0) -> None:
        """Send the process its first frame, once: `forks` workers to fork (at most its spare
        channels) and the calls to make before (small, so it never blocks)."""
        if self.prepared:
            return
        self.prepared = True
        forks = min(forks, len(self._spare))
        try:
            _write_frame(self.process.stdin, pickle.dumps((forks, tuple(calls)), protocol=pickle.HIGHEST_PROTOCOL))
        except OSError:                 # gone already: its channel will say so
            pass
        for task_out, reply_in in self._spare[:forks]:
            self.channels.append(_Channel(self.tasks, self.lock, os.fdopen(task_out, "wb"), os.fdopen(reply_in, "rb"),
                                          self.first_taken, self.kill, self.stalled_after, after=True))
        self._close_spare(forks)

    def _close_spare(self, used: int = 0) -> None:
        for task_out, reply_in in self._spare[used:]:
            os.close(task_out)
            os.close(reply_in)
        self._spare = []

    def kill(self) -> None:
        """SIGKILL the process and the workers it forked (its process group: a stalled one
        among them cannot end the others); every channel's pipe then ends."""
        try:
            if hasattr(os, "killpg"):
                os.killpg(self.process.pid, signal.SIGKILL)
            else:
                self.process.kill()
        except OSError:                 # the group has gone already
            pass

    def cpu_ticks(self) -> int:
        """Clock ticks of CPU the process has used (Linux /proc; 0 elsewhere)."""
        return process_ticks(self.process.pid)

    def close(self) -> None:
        """End the process (and its forked workers) at once: nothing is in flight (Figures
        waited), or the job failed and its figures are not wanted."""
        self._close_spare()
        if len(self.channels) == 1:
            self.process.kill()
        else:                           # SIGTERM: it kills and waits for its forked workers
            self.process.terminate()
        for channel in self.channels:
            channel.close_input()
        try:
            self.process.wait(timeout=FORKED_EXIT_S)
        except subprocess.TimeoutExpired:       # deep in a C call that outlasts the wait
            self.kill()
            self.process.wait()
        for channel in self.channels:
            channel.close()


FORKED_EXIT_S = 5.0
"""How long a worker with forked workers gets to end them before its group is killed."""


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


def process_ticks(pid: int) -> int:
    """Clock ticks of CPU (user + system) process `pid` has used (Linux /proc/<pid>/stat; 0
    where there is no such file)."""
    try:
        with open(f"/proc/{pid}/stat") as handle:
            fields = handle.read().rsplit(")", 1)[1].split()
    except (OSError, IndexError):
        return 0
    return int(fields[11]) + int(fields[12])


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


def idle_workers(cores: int | None = None, load: float | None = None, ours: int = 0) -> int:
    """One worker per core left idle, at most MOST_WORKERS. Idle: measured from /proc/stat
    since the command imported this module (while it read and checked its input), the
    ticks `ours` of the command's own worker counted as idle; else the cores less the
    command's own and the 1-minute load average (which lags). A worker pays 0.5 s of CPU
    for its interpreter and matplotlib; on a core that is not idle it only slows the
    command."""
    cores = (os.cpu_count() or 1) if cores is None else cores
    last = cpu_ticks()
    idle = None if load is not None or last is None else idle_cores_between(
        SINCE_IMPORT, (last[0] + ours, last[1]), cores)
    if idle is None:
        if load is None:
            try:
                load = os.getloadavg()[0]
            except (OSError, AttributeError):
                load = 0.0
        idle = cores - 1 - load
    return max(0, min(MOST_WORKERS, int(idle + 0.5)))


def workers_told() -> int | None:
    """The workers TRAJMATCH_DRAW asks for (inline = 0, or a count of 0 to 4); None when it
    is not set (the Drawing decides: idle_workers); InputError for any other value."""
    told = os.environ.get(INLINE_VARIABLE, "")
    wanted = told.strip().lower()
    if not wanted:
        return None
    if wanted == "inline":
        return 0
    if wanted not in ("0", "1", "2", "3", "4"):
        raise InputError("environment", [f"{INLINE_VARIABLE} = {shown(told)}: expected inline or a number of "
                                         "figure workers, 0 to 4"])
    return int(wanted)


class Drawing:
    """Where a command's figures and output files are written: worker processes (none: here)."""

    def __init__(self, workers: int | None = None, preload: tuple[str, ...] = (), prepare: tuple | None = None,
                 stalled_after: float = STALLED_S):
        """workers: how many (None: TRAJMATCH_DRAW's number, else one started at once and
        the others, or none, chosen by idle_workers when prepared). preload: modules the
        workers import while they wait (those whose classes the tasks' arguments are, so
        unpickling a task imports nothing); prepare: as Drawing.prepare (None: call that
        later, or submit without it); stalled_after: seconds a worker gets to answer a task
        (STALLED_S)."""
        told = workers_told() if workers is None else workers
        self._told, self._preload, self._prepared, self._stalled_after = told, preload, False, stalled_after
        self._tasks: queue.SimpleQueue[_Task | None] = queue.SimpleQueue()
        self._lock = threading.Lock()
        self._temporary: str | None = None
        if FORKS_WORKERS:               # one process; the others forked from it when prepared
            most = MOST_WORKERS if told is None else told
            self._workers = [] if most == 0 else [self._worker(spare=most - 1)]
        else:                           # a told count starts at once; unknown: one now, others when prepared
            self._workers = [self._worker() for _ in range(1 if told is None else told)]
        self._channels = [channel for worker in self._workers for channel in worker.channels]
        if prepare is not None:
            self.prepare(prepare)

    def prepare(self, calls=()) -> None:
        """Settle the workers and give them calls (function, args, kwargs) to make once warm,
        before their first task (figures made ahead: orchestrator.report.plots.
        prepare_run_figures). Unless told how many, keep as many as idle_workers measures
        since the command began (the first worker's own CPU counted as idle): none on a
        busy machine. The others are forked from the first (Linux: then MOST_WORKERS as
        soon as one is kept, since a forked worker costs no start-up) or started now. The
        first submit does this (with no calls) if the command has not; only the first
        call counts."""
        if self._prepared:
            return
        self._prepared = True
        wanted = self._told
        if wanted is None:
            wanted = idle_workers(ours=sum(worker.cpu_ticks() for worker in self._workers))
            if wanted == 0:
                self.close()
                return
            if FORKS_WORKERS:           # once one is worth keeping, so is a second: forked, it costs no start-up
                wanted = MOST_WORKERS
        if FORKS_WORKERS:
            for worker in self._workers:
                worker.prepare(calls, forks=wanted - 1)
        else:
            self._workers += [self._worker() for _ in range(wanted - len(self._workers))]
            for worker in self._workers:
                worker.prepare(calls)
        self._channels = [channel for worker in self._workers for channel in worker.channels]

    def _worker(self, spare: int = 0) -> _Worker:
        """A worker process, its TMPDIR a folder of this Drawing's, removed at close: a worker
        ends by SIGKILL or os._exit, so what it leaves there (matplotlib's own temporary
        config folder, made when the home's cannot be written) it never removes itself."""
        if self._temporary is None:
            self._temporary = tempfile.mkdtemp(prefix="trajmatch-drawing-")
        env = {**os.environ, "PYTHONPATH": _search_path(), "TMPDIR": self._temporary}
        return _Worker(self._tasks, self._lock, self._preload, env, self._stalled_after, spare)

    def submit(self, function, *args, **kwargs) -> _Task:
        """function(*args, **kwargs) in a worker (or now, here, when none is left); the task."""
        self.prepare(())
        task = _Task(function, args, kwargs)
        with self._lock:
            queued = any(channel.alive for channel in self._channels)
            if queued:
                self._tasks.put(task)
        if not queued:
            task.run_here()
        return task

    def close(self) -> None:
        """End the workers at once: their tasks were waited for (Figures) or are not wanted (a
        failed job), and an interpreter holding matplotlib takes 0.3 s to exit by itself."""
        self._prepared = True
        for _ in self._channels:
            self._tasks.put(None)
        for worker in self._workers:
            worker.close()
        self._workers, self._channels = [], []
        if self._temporary is not None:
            shutil.rmtree(self._temporary, ignore_errors=True)
            self._temporary = None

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
    """The worker's loop (python -m orchestrator.report.drawing [--channel=IN,OUT ...]
    [module ...]): warm up; read stdin's first frame, (forks, calls); make the calls; fork
    `forks` workers, one per --channel (each serves its pipes, with what was prepared);
    serve stdin's tasks until it closes; then end the forked workers."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if hasattr(os, "nice"):
        os.nice(NICENESS)
    replies = os.fdopen(os.dup(1), "wb")
    os.dup2(2, 1)
    channels = [tuple(int(fd) for fd in arg[len(CHANNEL_OPTION):].split(","))
                for arg in sys.argv[1:] if arg.startswith(CHANNEL_OPTION)]
    warm_up(tuple(arg for arg in sys.argv[1:] if not arg.startswith(CHANNEL_OPTION)))
    try:
        forks, calls = pickle.loads(_read_frame(sys.stdin.buffer))
    except EOFError:                    # the command ended already (or drew nothing)
        return
    _prepare(calls)
    forked = [_fork_worker(channels, k, replies) for k in range(min(forks, len(channels)))]
    for task_in, reply_out in channels:
        os.close(task_in)
        os.close(reply_out)

    def end_forked(*_) -> None:
        for pid in forked:
            try:
                os.kill(pid, signal.SIGKILL)
                os.waitpid(pid, 0)
            except OSError:         # gone already, and waited for
                pass
        os._exit(0)

    signal.signal(signal.SIGTERM, end_forked)
    _serve_tasks(sys.stdin.buffer, replies)
    end_forked()


def _prepare(calls) -> None:
    """Make each preparation; one that fails is skipped (it only saves time: its task does
    the same work and reports the error)."""
    for function, args, kwargs in calls:
        try:
            function(*args, **kwargs)
        except Exception:
            pass


def _fork_worker(channels: list[tuple[int, ...]], k: int, replies) -> int:
    """Fork a worker serving channels[k]; in this process, its pid. The child keeps no other
    worker's pipe open (so each one's end reads as EOF in the command) and ends, without the
    interpreter's shutdown, when its input closes."""
    pid = os.fork()
    if pid:
        return pid
    for j, (task_in, reply_out) in enumerate(channels):
        if j != k:
            os.close(task_in)
            os.close(reply_out)
    replies.close()
    os.nice(FORKED_NICENESS)
    nothing = os.open(os.devnull, os.O_RDONLY)
    os.dup2(nothing, 0)
    os.close(nothing)
    task_in, reply_out = channels[k]
    try:
        _serve_tasks(os.fdopen(task_in, "rb"), os.fdopen(reply_out, "wb"))
    finally:
        os._exit(0)


def _serve_tasks(requests, replies) -> None:
    """Run each task framed on `requests` and frame its reply on `replies`, until EOF."""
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
        try:
            _write_frame(replies, data)
        except OSError:                 # no reader: the command has gone (killed); end quietly
            return


if __name__ == "__main__":
    serve()
