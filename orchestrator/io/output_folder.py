"""Run output folders, written atomically, and the files in them.

A run writes into a hidden staging folder beside OUTDIR and renames it into
place when complete, so OUTDIR is either absent, the previous run's, or this
run's, never half-written. An existing OUTDIR is replaced only with force.
"""

import shutil
from pathlib import Path

from ..errors import InputError
from .atomic import partial_path, replace_folder
from .serialise import write_json


class OutputFolder:
    """Staging folder for one run's outputs; `commit()` moves it to its final place."""

    def __init__(self, path, force: bool = False):
        self.path = Path(path).resolve()
        if self.path.exists() and not force:
            raise InputError(self.path, ["output folder exists; pass --force to replace it"])
        if self.path.exists() and not self.path.is_dir():
            raise InputError(self.path, ["exists and is not a folder"])
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.staging = partial_path(self.path)
        shutil.rmtree(self.staging, ignore_errors=True)
        self.staging.mkdir()

    def file(self, name: str) -> Path:
        return self.staging / name

    def write_json(self, name: str, data) -> Path:
        return write_json(self.file(name), data)

    def commit(self) -> Path:
        return replace_folder(self.staging, self.path)

    def discard(self) -> None:
        shutil.rmtree(self.staging, ignore_errors=True)

    def __enter__(self):
        return self

    def __exit__(self, kind, _value, _traceback):
        """Commit on success; drop the staging folder if the run raised."""
        if kind is None:
            self.commit()
        else:
            self.discard()
