"""Run folders that fill as points finish: append, flush, resume.

The long commands (surface, robustness) write into OUTDIR itself while they
run, unlike orchestrator.io.output_folder.OutputFolder, which stages a whole run and
renames it into place at the end. A surface or a Monte Carlo run can take
hours on a cluster; staging would hide or throw away everything computed before
an interruption, a crash or a lost connection, and `--resume` needs to find it
in a known place. So OUTDIR is marked by its run.json (the run's parameters),
points.csv gets one row per finished point (appended, flushed: a killed
process loses at most the row it was writing), and index.txt gets the point's
key after its row is flushed (the record of what is done). The summary, plots
and tables derived at the end are each replaced atomically (temp file + rename).

On resume the folder's run.json must equal the new run's parameters; rows
without an index line (cut short) and rows of status "error" (the engine
lost them) are dropped, so exactly the missing points are computed again.
Nothing of the rows is kept here: resume reads points.csv and index.txt side
by side, a line at a time (the index lists the keys in the order of the rows),
hands each row it keeps to the caller's `on_row` (a study's streamed statistics,
its record of what is done), and then cuts both files after the last row kept,
or, when a row in the middle is dropped, rewrites them as it reads.

The folder carries trajmatch's marker (orchestrator.io.replace_guard), which lists every
file handed out by `file()`: `--force` replaces it only while it holds nothing else. While
a RunFolder is open (from its creation to the end of its with-block) it holds an exclusive
lock on the folder (flock on POSIX), so a second run into the same folder, `--resume` or
`--force`, is refused at once instead of computing the same points again.
"""

import csv
import io
import json
import os
import shutil
from collections.abc import Callable
from pathlib import Path
from typing import TextIO

import numpy as np

from ..errors import InputError
from .atomic import write_atomic
from .input_file import resolved_or_refused
from .replace_guard import check_replaceable, marked_entries, write_marker
from .serialise import plain, write_json

RUN_FILE, POINTS_FILE, INDEX_FILE = "run.json", "points.csv", "index.txt"
REPORT_FILE = "report.html"
"""Written by orchestrator.report.html beside the run's files."""
FORMAT = 1

try:
    import fcntl
except ImportError:                  # Windows: no flock; runs into one folder are not locked out
    fcntl = None  # type: ignore[assignment]


def _clean(text: str) -> str:
    return " ".join(str(text).split())


class RunFolder:
    """OUTDIR of a streaming run. Use as a context manager around the computation.

    parameters: what defines the run (compared on resume). info: written beside
    them, not compared (paths, versions). columns: the CSV header; its first
    column is the point's key. inputs: the run's input files (with force, a folder
    holding one is never replaced; orchestrator.io.replace_guard). on_row: called on
    resume with each row kept (its cells, the text of each column), in the folder's order.
    kept: how many. start: (points bytes, index bytes, rows) of a prefix the caller has
    already counted (a checkpoint, position()): resume reads from there, when prefix_holds.
    """

    def __init__(self, path, parameters: dict, columns: list[str], *, resume: bool = False,
                 force: bool = False, info: dict | None = None, inputs=(),
                 on_row: Callable[[list[str]], None] | None = None, start: tuple | None = None):
        self.path = resolved_or_refused(path)
        self.columns = list(columns)
        self.parameters = plain(parameters)
        self.kept = 0
        self._on_row = on_row
        self._start = start
        self._points: TextIO | None = None
        self._index: TextIO | None = None
        self._lock: int | None = None
        if resume and force:
            raise InputError("command line", ["--resume and --force exclude each other"])
        if self.path.exists() and not self.path.is_dir():
            raise InputError(self.path, ["exists and is not a folder"])
        if resume and not (self.path / RUN_FILE).is_file():
            raise InputError(self.path, [f"nothing to resume: no {RUN_FILE} in this folder"])
        self.path.mkdir(parents=True, exist_ok=True)
        self._lock = _lock_folder(self.path)
        try:
            self._open(resume, force, info, inputs)
        except BaseException:
            self._unlock()
            raise

    def _open(self, resume: bool, force: bool, info: dict | None, inputs) -> None:
        """Under the lock: resume the folder's run, or start this one (replacing with force)."""
        self.entries = {RUN_FILE, POINTS_FILE, INDEX_FILE, REPORT_FILE}
        if resume:
            self._check_same_run()
            self.entries |= marked_entries(self.path) or set()
            write_marker(self.path, self.entries)
            self._recover()
            return
        if any(self.path.iterdir()):
            if not force:
                raise InputError(self.path, ["output folder exists; pass --resume to continue "
                                             "its run or --force to replace it"])
            check_replaceable(self.path, inputs)
            _empty(self.path)                 # the folder itself stays: it is what is locked
        write_marker(self.path, self.entries)
        write_json(self.path / RUN_FILE, {"format": FORMAT, "parameters": self.parameters,
                                          "info": info or {}})
        write_atomic(self.path / POINTS_FILE, _csv_line(self.columns))
        write_atomic(self.path / INDEX_FILE, "")

    def _unlock(self) -> None:
        if self._lock is not None:
            os.close(self._lock)             # closing the descriptor releases the flock
            self._lock = None

    def __del__(self):
        self._unlock()

    def _check_same_run(self) -> None:
        try:
            stored = json.loads((self.path / RUN_FILE).read_text())
        except ValueError as error:
            raise InputError(self.path / RUN_FILE, [f"not readable: {error}"]) from None
        if not isinstance(stored, dict) or not isinstance(stored.get("parameters", {}), dict):
            raise InputError(self.path / RUN_FILE, ["not a run description (a JSON object with parameters)"])
        old = stored.get("parameters", {})
        if stored.get("format") != FORMAT or old != self.parameters:
            keys = sorted(k for k in set(old) | set(self.parameters) if old.get(k) != self.parameters.get(k))
            raise InputError(self.path, [
                f"--resume: this run's parameters differ from the folder's ({RUN_FILE}): "
                + "; ".join(f"{k}: folder {old.get(k)!r}, now {self.parameters.get(k)!r}" for k in keys)])

    def _recover(self) -> None:
        """Keep the rows that are complete, indexed and not engine errors (see the module's
        docstring): both files read a line at a time, never held."""
        points, index = self.path / POINTS_FILE, self.path / INDEX_FILE
        if not points.is_file():
            write_atomic(points, _csv_line(self.columns))
            write_atomic(index, "")
            return
        if not index.is_file():
            index.write_text("")
        temps = (points.with_suffix(".csv.tmp"), index.with_suffix(".txt.tmp"))
        rewrite: list = []                  # the temp files' handles, once a row is dropped
        ends = [0, 0]                       # bytes of each file up to the last row kept
        try:
            with open(points, "rb") as rows, open(index, "rb") as keys:
                ends = self._skip_counted(points, rows, keys)
                for line, key_line, row in self._lines(rows if ends[0] else _Nothing(), keys):
                    if row is None and not rewrite:      # dropped: copy what was kept, then go on
                        rewrite += [open(temps[0], "wb"), open(temps[1], "wb")]
                        for source, target, end in zip((points, index), rewrite, ends, strict=True):
                            with open(source, "rb") as handle:
                                target.write(handle.read(end))
                    if row is None:
                        continue
                    self.kept += 1
                    if rewrite:
                        rewrite[0].write(line)
                        rewrite[1].write(key_line)
                    else:
                        ends[0] += len(line)
                        ends[1] += len(key_line)
                    if self._on_row is not None:
                        self._on_row(row)
        finally:
            for handle in rewrite:
                handle.close()
        if rewrite:
            os.replace(temps[0], points)
            os.replace(temps[1], index)
        elif ends[0] == 0:
            write_atomic(points, _csv_line(self.columns))
            write_atomic(index, "")
        else:
            os.truncate(points, ends[0])
            os.truncate(index, ends[1])

    def position(self) -> tuple[int, int, int]:
        """(points.csv bytes, index.txt bytes, rows) written so far: a checkpoint's `start`."""
        if self._points is None or self._index is None:
            raise RuntimeError("RunFolder.position outside its with-block")
        return (os.fstat(self._points.fileno()).st_size, os.fstat(self._index.fileno()).st_size,
                self.kept + self._appended)

    @staticmethod
    def prefix_holds(path, start: tuple, last_key: str) -> bool:
        """Whether the folder's files still begin with a checkpoint's prefix: both at least that
        long, and the index line ending at its offset is `last_key` (so the rows before are the
        ones counted)."""
        points_bytes, index_bytes, rows = start
        path = Path(path)
        try:
            if (path / POINTS_FILE).stat().st_size < points_bytes or rows < 0:
                return False
            with open(path / INDEX_FILE, "rb") as keys, open(path / POINTS_FILE, "rb") as lines:
                line = f"{last_key}\n".encode()
                keys.seek(max(0, index_bytes - len(line)))
                lines.seek(max(0, points_bytes - 1))
                return (index_bytes >= len(line) and keys.read(len(line)) == line
                        and lines.read(1) == b"\n")
        except OSError:
            return False

    def _skip_counted(self, points: Path, rows, keys) -> list[int]:
        """Past the header, and past the prefix the caller counted (start): [points, index]
        bytes read, both files positioned there."""
        ends = [self._header_length(points, rows.readline()), 0]
        if ends[0] and self._start is not None:
            ends = [self._start[0], self._start[1]]
            self.kept = self._start[2]
            rows.seek(ends[0])
            keys.seek(ends[1])
        return ends

    def _header_length(self, points: Path, header: bytes) -> int:
        """Bytes of points.csv's header line (0 when it is cut); InputError if its columns differ."""
        if not header.endswith(b"\n"):
            return 0
        if next(csv.reader([header.decode()])) != self.columns:
            raise InputError(points, ["columns differ from this run's; cannot resume"])
        return len(header)

    def _lines(self, rows, keys):
        """(row line, index line, cells or None when dropped) side by side, up to the first row
        cut short or never indexed. A line without a quote (a cell holds no line break, _clean,
        and only text cells can hold a comma or a quote) is split on its commas; others are
        parsed by csv."""
        columns = self.columns
        status_at = columns.index("status") if "status" in columns else None
        while lines := rows.readlines(1 << 20):
            for line in lines:
                key_line = keys.readline()
                if not (line.endswith(b"\n") and key_line.endswith(b"\n")):
                    return
                text = line.decode()
                row = text[:-1].split(",") if '"' not in text else next(csv.reader([text]), [])
                good = (len(row) == len(columns) and row[0] == key_line[:-1].decode()
                        and (status_at is None or row[status_at] != "error"))
                yield line, key_line, row if good else None


    def __enter__(self):
        self._appended = 0
        self._points = open(self.path / POINTS_FILE, "a", newline="")
        self._writer = csv.writer(self._points, lineterminator="\n")
        self._index = open(self.path / INDEX_FILE, "a")
        return self

    def append(self, row: dict) -> list[str]:
        """One finished point: its row, flushed, then its key in the index; its cells as written
        (what a resume hands to on_row)."""
        if self._points is None or self._index is None:
            raise RuntimeError("RunFolder.append outside its with-block")
        key = str(row[self.columns[0]])
        cells = [_cell(row.get(c, "")) for c in self.columns]
        self._writer.writerow(cells)
        self._points.flush()
        self._index.write(f"{key}\n")
        self._index.flush()
        self._appended += 1
        return cells

    def __exit__(self, *_exc):
        try:
            for handle in (self._points, self._index):
                if handle is not None:
                    try:
                        handle.flush()
                        os.fsync(handle.fileno())
                    finally:
                        handle.close()  # closed even when a full disk fails the flush
        finally:
            self._points = self._index = None
            self._unlock()

    def file(self, name: str) -> Path:
        """The path of an output named `name`, listed in the folder's marker first (so that
        --force may replace what this run wrote there)."""
        if name not in self.entries:
            self.entries.add(name)
            write_marker(self.path, self.entries)
        return self.path / name


class _Nothing:
    """A file with no more lines (points.csv without a complete header)."""

    def readlines(self, _hint: int) -> list:
        return []


def _lock_folder(path: Path) -> int | None:
    """An exclusive lock on the folder (its open descriptor; None where there is no flock);
    InputError if another run holds it."""
    if fcntl is None:
        return None
    descriptor = os.open(path, os.O_RDONLY)
    try:
        fcntl.flock(descriptor, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(descriptor)
        raise InputError(path, ["another trajmatch run is writing this folder; wait for it to end "
                                "(or stop it) before resuming or replacing it, or choose another -o"]) from None
    return descriptor


def _empty(path: Path) -> None:
    """Remove everything inside `path` (checked replaceable), keeping the folder."""
    for entry in path.iterdir():
        if entry.is_dir() and not entry.is_symlink():
            shutil.rmtree(entry)
        else:
            entry.unlink()


def _cell(value) -> str:
    if type(value) is float:
        return repr(value)            # round-trips exactly
    if isinstance(value, (bool, np.bool_)):
        return "true" if value else "false"
    if isinstance(value, (float, np.floating)):
        return repr(float(value))     # round-trips exactly
    return _clean(value) if isinstance(value, str) else str(value)


def _csv_line(cells: list[str]) -> str:
    buffer = io.StringIO()
    csv.writer(buffer, lineterminator="\n").writerow(cells)
    return buffer.getvalue()


def read_points(path: Path) -> dict[str, dict]:
    """Rows of a run folder's points.csv by key (the last row of a key wins)."""
    with open(Path(path) / POINTS_FILE, newline="") as handle:
        reader = csv.DictReader(handle)
        key = (reader.fieldnames or [""])[0]
        return {row[key]: row for row in reader}
