"""Trajectory tables: the flown states of several runs on one time grid, as CSV (SI units)."""

import csv
from pathlib import Path

import numpy as np

from rv6dof.domain import altitude_of
from rv6dof.frames import STATE_NAMES

from .atomic import atomic_file


def flight_columns(states: np.ndarray, earth=None) -> dict[str, np.ndarray]:
    """State columns plus altitude (m) and speed (m/s, inertial) for tables and plots.

    earth: the round Earth or body (rv6dof.earth.RoundEarth) the states fly over, for the
    geodetic altitude; None: the flat Earth's -Z."""
    columns = {name: states[:, i] for i, name in enumerate(STATE_NAMES)}
    columns["altitude"] = -states[:, 2] if earth is None else np.array(
        [altitude_of(state, earth) for state in states], dtype=float).reshape(-1)
    columns["speed"] = np.linalg.norm(states[:, 5:8], axis=1)
    return columns


def write_trajectories_csv(path: Path, times: np.ndarray, runs: dict[str, np.ndarray],
                           comments: tuple[str, ...] = (), earth=None) -> None:
    """time_s, then <run>_<channel> for every run (states and altitude, speed), SI units.

    Every number is written as Python's repr of the float (the shortest text that reads
    back to the same double). A run shorter than the grid (a failed candidate) is padded
    with empty cells. `comments` become leading '# ' lines; earth: as flight_columns. The
    file appears whole or not at all (a full disk leaves no file cut mid-row).
    """
    tables = {name: flight_columns(states, earth) for name, states in runs.items()}
    header = ["time_s"] + [f"{run}_{channel}" for run, cols in tables.items() for channel in cols]
    n = len(times)
    columns = [_cells(times, n)] + [_cells(column, n) for cols in tables.values() for column in cols.values()]
    with atomic_file(path) as partial, open(partial, "w", newline="") as handle:
        for line in comments:
            handle.write(f"# {line}\n")
        csv.writer(handle, lineterminator="\r\n").writerow(header)       # names quoted as they need
        # the cells are numbers' repr or empty: nothing to quote, so the lines are joined directly
        handle.writelines(",".join(row) + "\r\n" for row in zip(*columns, strict=True))


def _cells(values, n: int) -> list[str]:
    """The first n values as repr text (one tolist, then repr of Python floats: no per-cell
    numpy indexing), padded with empty cells to n."""
    cells = list(map(repr, np.asarray(values, dtype=np.float64)[:n].tolist()))
    return cells + [""] * (n - len(cells))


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
