"""Run output folders, written atomically, and the files in them.

A run writes into a hidden staging folder beside OUTDIR and renames it into
place when complete, so OUTDIR is either absent, the previous run's, or this
run's, never half-written. An existing OUTDIR is replaced only with force.
"""

import csv
import json
import os
import shutil
from pathlib import Path

import numpy as np

from rv6dof.frames import STATE_NAMES

from .errors import InputError


class OutputFolder:
    """Staging folder for one run's outputs; `commit()` moves it to its final place."""

    def __init__(self, path, force: bool = False):
        self.path = Path(path).resolve()
        if self.path.exists() and not force:
            raise InputError(self.path, ["output folder exists; pass --force to replace it"])
        if self.path.exists() and not self.path.is_dir():
            raise InputError(self.path, ["exists and is not a folder"])
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.staging = self.path.parent / f".{self.path.name}.partial-{os.getpid()}"
        shutil.rmtree(self.staging, ignore_errors=True)
        self.staging.mkdir()

    def file(self, name: str) -> Path:
        return self.staging / name

    def write_json(self, name: str, data) -> Path:
        path = self.file(name)
        path.write_text(json.dumps(data, indent=2, default=_json_default, allow_nan=True) + "\n")
        return path

    def commit(self) -> Path:
        old = None
        if self.path.exists():
            old = self.path.parent / f".{self.path.name}.old-{os.getpid()}"
            os.replace(self.path, old)
        os.replace(self.staging, self.path)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
        return self.path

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


def _json_default(value):
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def flight_columns(states: np.ndarray) -> dict[str, np.ndarray]:
    """State columns plus altitude (m) and speed (m/s) for tables and plots."""
    columns = {name: states[:, i] for i, name in enumerate(STATE_NAMES)}
    columns["altitude"] = -states[:, 2]
    columns["speed"] = np.linalg.norm(states[:, 5:8], axis=1)
    return columns


def write_trajectories_csv(path: Path, times: np.ndarray, runs: dict[str, np.ndarray],
                           comments: tuple[str, ...] = ()) -> None:
    """time_s, then <run>_<channel> for every run (states and altitude, speed), SI units.

    A run shorter than the grid (a failed candidate) is padded with empty cells.
    `comments` become leading '# ' lines.
    """
    tables = {name: flight_columns(states) for name, states in runs.items()}
    header = ["time_s"] + [f"{run}_{channel}" for run, cols in tables.items() for channel in cols]
    with open(path, "w", newline="") as handle:
        for line in comments:
            handle.write(f"# {line}\n")
        writer = csv.writer(handle)
        writer.writerow(header)
        for i, t in enumerate(times):
            row = [repr(float(t))]
            for cols in tables.values():
                row += [repr(float(c[i])) if i < len(c) else "" for c in cols.values()]
            writer.writerow(row)


def read_trajectories_csv(path: Path) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Inverse of write_trajectories_csv: (times, {run: states (n, 11)})."""
    with open(path, newline="") as handle:
        rows = list(csv.reader(row for row in handle if not row.startswith("#")))
    header, body = rows[0], rows[1:]
    data = np.array([[float(v) if v else np.nan for v in row] for row in body])
    runs = sorted({h.rsplit("_", 1)[0] for h in header[1:] if h.endswith("_X")})
    states = {}
    for run in runs:
        states[run] = np.column_stack([data[:, header.index(f"{run}_{n}")] for n in STATE_NAMES])
    return data[:, 0], states
