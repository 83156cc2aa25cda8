"""The orchestrator's exception types."""

import reprlib
from collections.abc import Sequence
from pathlib import Path


class InputError(ValueError):
    """Bad user input: every problem found, each as 'file: key.path: value reason'."""

    def __init__(self, source: str | Path, problems: Sequence[str]):
        self.source = str(source)
        self.problems = tuple(problems)
        super().__init__("\n".join(f"{self.source}: {p}" for p in self.problems))


class RunError(RuntimeError):
    """A run that could not be carried out (FMU missing, target rejected, ...)."""


SHOWN_CHARACTERS = 80
"""At most this many characters of a value quoted in a message."""

_REPR = reprlib.Repr()
_REPR.maxlevel, _REPR.maxstring, _REPR.maxother = 3, SHOWN_CHARACTERS, SHOWN_CHARACTERS


def shown(value) -> str:
    """A value's repr for a message, bounded: nested and long values are cut (never built whole)."""
    text = _REPR.repr(value)
    return text if len(text) <= SHOWN_CHARACTERS else text[:SHOWN_CHARACTERS - 3] + "..."


class OutputError(RunError):
    """Outputs that could not be written or put in place; the message says where what was
    written is kept."""


def os_error_text(error: OSError) -> str:
    """'PATH: reason' of a failed file operation."""
    reason = error.strerror or str(error)
    return f"{error.filename}: {reason}" if error.filename else reason
