"""The orchestrator's exception types."""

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
