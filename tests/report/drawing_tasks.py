"""Tasks for tests/report/test_drawing.py, importable by a drawing worker process."""

import os
import signal
import time
from pathlib import Path


def write_text(path: Path, text: str) -> str:
    """Write `text` to `path`; return the writing process's pid as text."""
    Path(path).write_text(text)
    return str(os.getpid())


def chatty(path: Path) -> int:
    """Print to stdout (the worker's replies must not see it), then write the file."""
    print("a task printing to stdout " * 200)
    Path(path).write_text("written")
    return os.getpid()


def die_unless(pid: int, path: Path) -> int:
    """SIGKILL the calling process unless it is `pid`; there, write `path`."""
    if os.getpid() != pid:
        os.kill(os.getpid(), signal.SIGKILL)
    Path(path).write_text(f"written by {os.getpid()}")
    return os.getpid()


def fail(message: str) -> None:
    raise ValueError(message)


def slow_write(path: Path, seconds: float) -> int:
    """Sleep, then write `path` (time for a signal to arrive meanwhile)."""
    time.sleep(seconds)
    Path(path).write_text("done")
    return os.getpid()


def own_pid() -> int:
    return os.getpid()


def interval(seconds: float) -> tuple[int, float, float]:
    """(pid, start, end) of a sleep of `seconds` (wall clock, comparable across processes)."""
    started = time.time()
    time.sleep(seconds)
    return os.getpid(), started, time.time()


class TwoPartError(Exception):
    """An exception that pickles but cannot be rebuilt from its args (its __init__ takes two)."""

    def __init__(self, first, second):
        super().__init__(f"{first} and {second}")


def fail_oddly() -> None:
    raise TwoPartError("the channel", "its units")


PREPARED: list[str] = []


def remember(text: str) -> None:
    """A preparation: note `text` in this process (the workers forked after it inherit it)."""
    PREPARED.append(text)


def what_this_worker_has(seconds: float = 0.0) -> tuple[int, int, list[str], bool]:
    """(pid, parent pid, what was prepared here, whether matplotlib is imported), after a
    sleep of `seconds` (time for the other worker to take the next task)."""
    import sys

    time.sleep(seconds)
    return os.getpid(), os.getppid(), list(PREPARED), "matplotlib" in sys.modules


def deaf_to_sigterm(path: Path, seconds: float) -> None:
    """Block SIGTERM, say so in `path`, then sleep: a worker stuck where SIGTERM cannot end it."""
    signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGTERM})
    Path(path).write_text(str(os.getpid()))
    time.sleep(seconds)


def write_slowly(marker: Path, path: Path, seconds: float) -> int:
    """Say this process's pid in `marker` (whole), then write `path` atomically in two halves
    `seconds` apart: 'written by PID'. Killed meanwhile, it leaves `path` absent, never half."""
    from orchestrator.io.atomic import atomic_file, write_atomic

    write_atomic(marker, str(os.getpid()))
    with atomic_file(path) as partial, open(partial, "w") as handle:
        handle.write("written ")
        handle.flush()
        time.sleep(seconds)
        handle.write(f"by {os.getpid()}")
    return os.getpid()
