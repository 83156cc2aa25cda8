"""The one exception type of the aerodynamic database tools, and reading their input files."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path


class AeroInputError(ValueError):
    """Bad geometry file or database: every problem found, on one line.

    Each problem is ``"key.path: value reason"``; the message prefixes each
    with the file name, e.g. ``example.yaml: geometry.base_radius_m: -0.25
    must be > 0``, and joins them with ``"; "``.
    """

    def __init__(self, source: str | Path, problems: Sequence[str]):
        self.source = str(source)
        self.problems = tuple(problems)
        super().__init__("; ".join(f"{self.source}: {p}" for p in self.problems))


def read_input(path: str | Path) -> str:
    """A geometry or database file's text; AeroInputError naming the file if unreadable."""
    try:
        return Path(path).read_text(encoding="utf-8")
    except OSError as exc:
        raise AeroInputError(path, [f"cannot read: {exc.strerror or exc}"]) from exc
