"""Figures for tests/report/test_drawing.py: module-level, so a figure worker can run them."""

import os
import signal
import time
from pathlib import Path


def write_text(path: Path, text: str) -> int:
    """Write `text` to `path`; return the writing process's pid."""
    Path(path).write_text(text)
    return os.getpid()


def die_unless(pid: int, path: Path) -> int:
    """SIGKILL the calling process unless it is `pid`; there, write `path`."""
    if os.getpid() != pid:
        os.kill(os.getpid(), signal.SIGKILL)
    Path(path).write_text(f"written by {os.getpid()}")
    return os.getpid()


def fail(path: Path, message: str) -> None:
    """A figure that cannot be drawn (its data is wrong)."""
    raise ValueError(message)


def sigint_ignored() -> bool:
    """Whether this process leaves Ctrl-C to its command (a worker does)."""
    return signal.getsignal(signal.SIGINT) == signal.SIG_IGN


def stall_unless(pid: int, path: Path) -> int:
    """Stall (sleep ten minutes) unless the calling process is `pid`; there, write `path`."""
    if os.getpid() != pid:
        time.sleep(600)
    Path(path).write_text(f"written by {os.getpid()}")
    return os.getpid()
