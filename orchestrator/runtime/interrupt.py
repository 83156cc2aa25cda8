"""Ctrl-C and SIGTERM as a request to stop, honoured between evaluations.

A signal handler runs wherever the main thread happens to be, often inside
the FMU slave's Python code; an exception raised there would come back as
fmi2Fatal (docs/interop.md). So the handler only records the signal, and the
work polls `StopRequest.requested` between evaluations. Worker processes
ignore SIGINT (their parent stops them).
"""

import signal
from collections.abc import Iterator
from contextlib import contextmanager

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class StopRequest:
    """The first stop signal received, if any; calling it says whether to stop."""

    def __init__(self) -> None:
        self.signal: int | None = None

    def _record(self, signum, _frame) -> None:
        if self.signal is None:
            self.signal = signum

    @property
    def requested(self) -> bool:
        return self.signal is not None

    def __call__(self) -> bool:
        return self.requested

    @property
    def exit_code(self) -> int:
        """128 + the signal's number, the shell's convention (130 for Ctrl-C)."""
        return 128 + int(self.signal or signal.SIGINT)


@contextmanager
def stop_on_signals() -> Iterator[StopRequest]:
    """Record SIGINT and SIGTERM instead of raising; the previous handlers come back after."""
    request = StopRequest()
    previous = {s: signal.signal(s, request._record) for s in STOP_SIGNALS}
    try:
        yield request
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)


@contextmanager
def signals_blocked() -> Iterator[None]:
    """Hold SIGINT and SIGTERM while starting worker processes (and their helper
    threads): a child inherits the mask, so a Ctrl-C cannot kill it before
    `ignore_interrupts` has run in it. A signal held meanwhile arrives after."""
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, STOP_SIGNALS)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)


def ignore_interrupts() -> None:
    """In a worker process: ignore SIGINT (the parent stops the workers), then
    take signals again (SIGTERM keeps its default: the parent's way to stop it)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, STOP_SIGNALS)


def ignore_stop_signals() -> None:
    """Ignore SIGINT and SIGTERM from now on: for the last moments of a command whose
    outcome is written and whose exit code is decided (the interpreter's shutdown
    would otherwise die of the signal's default action)."""
    for signum in STOP_SIGNALS:
        signal.signal(signum, signal.SIG_IGN)
