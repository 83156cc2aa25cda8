"""Run output folders, written atomically, and the files in them.

A run writes into a hidden staging folder beside OUTDIR and renames it into
place when complete, so OUTDIR is either absent, the previous run's, or this
run's, never half-written. An existing OUTDIR is replaced only with force.
Staging folders of killed runs (their process gone) are removed by the next
run into the same parent. When writing fails (a full disk) or another run put
its OUTDIR in place at the same moment, what this run wrote is kept, visibly,
as OUTDIR.kept-PID, and OutputError says so, naming the file that failed. Every file
is itself written atomically, so none is left cut short under its own name. Every OUTDIR
carries the MARKER file listing what the run wrote; --force replaces only such a folder
holding nothing else, and a run sweeps only marked staging folders
(orchestrator.io.replace_guard).
"""

import os
import shutil
from pathlib import Path

from ..errors import InputError, OutputError, os_error_text
from .atomic import partial_path, replace_folder
from .input_file import resolved_or_refused
from .replace_guard import (
    MARKER,
    check_replaceable,
    remove_stale_staging,
    tree_entries,
    why_not_replaceable,
    write_marker,
)
from .serialise import write_json

__all__ = ["MARKER", "OutputFolder"]


class OutputFolder:
    """Staging folder for one run's outputs; `commit()` moves it to its final place.

    inputs: the run's input files; with force, a folder holding one is never replaced.
    """

    def __init__(self, path, force: bool = False, inputs=()):
        self.path = resolved_or_refused(path)
        self.force = force
        if self.path.exists() and not force:
            raise InputError(self.path, ["output folder exists; pass --force to replace it"])
        if self.path.exists() and not self.path.is_dir():
            raise InputError(self.path, ["exists and is not a folder"])
        if self.path.exists():
            check_replaceable(self.path, inputs)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        remove_stale_staging(self.path.parent)
        self.staging = partial_path(self.path)
        shutil.rmtree(self.staging, ignore_errors=True)
        self.staging.mkdir()
        write_marker(self.staging)

    def file(self, name: str) -> Path:
        return self.staging / name

    def write_json(self, name: str, data) -> Path:
        return write_json(self.file(name), data)

    def commit(self) -> Path:
        reason = why_not_replaceable(self.path) if self.force and self.path.is_dir() else None
        if reason is not None:           # the folder changed since the run started
            raise OutputError(f"{self.path} {reason}; {self._keep()}")
        try:
            write_marker(self.staging, tree_entries(self.staging))   # what a later --force may replace
        except OSError as error:
            raise OutputError(f"cannot write {self._named(error)}; {self._keep()}") from None
        try:
            return replace_folder(self.staging, self.path, replace=self.force)
        except OSError as error:
            raise OutputError(f"cannot put the outputs in place at {self.path} ({error.strerror}: "
                              f"another run may have written it meanwhile); {self._keep()}") from None

    def _named(self, error: OSError) -> str:
        """'FILE: reason' of a failed write, FILE relative to the run folder when it is one of its own."""
        name = Path(error.filename) if error.filename else None
        if name is not None and self.staging in name.parents:
            return f"{name.relative_to(self.staging)}: {error.strerror or error}"
        return os_error_text(error)

    def _keep(self) -> str:
        """Move the staging folder to OUTDIR.kept-PID; where the outputs now are, as text."""
        kept = self.path.with_name(f"{self.path.name}.kept-{os.getpid()}")
        try:
            write_marker(self.staging, tree_entries(self.staging))   # so that --force may replace it later
        except OSError:
            pass
        try:
            os.replace(self.staging, kept)
        except OSError:
            return f"what was written is in {self.staging}"
        return f"what was written is in {kept}"

    def discard(self) -> None:
        shutil.rmtree(self.staging, ignore_errors=True)

    def __enter__(self):
        return self

    def __exit__(self, kind, value, _traceback):
        """Commit on success; keep what was written if writing failed; else drop it."""
        if kind is None:
            self.commit()
        elif issubclass(kind, OSError) and self.staging.is_dir() and any(self.staging.iterdir()):
            raise OutputError(f"cannot write {self._named(value)}; {self._keep()}") from None
        else:
            self.discard()
