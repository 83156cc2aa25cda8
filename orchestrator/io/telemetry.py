"""Reference histories from CSV, Parquet or HDF5 files: a time column and channel columns (docs/matching.md).

The file: UTF-8 (a leading byte-order mark is ignored), optional comment lines
starting with '#', one header line of column names, then one line per sample,
cells separated by commas and quoted as the csv module reads them (what a
spreadsheet or pandas' QUOTE_ALL writes: "w_mps", "6990.2"). A number is plain
ASCII decimal (NUMBER: sign, digits, point, exponent); an empty cell or nan is
a gap (that sample of that channel is masked); the time column must be finite
and strictly increasing. Times are seconds, milliseconds or ISO 8601 date-times
(TIME_UNITS), taken from a time zero (`zero`: a time in the column's own unit,
or "first", its first sample), so absolute timestamps (Unix seconds, UTC
date-times) start the flight at t = 0.
Each channel is converted to SI with the unit the scenario declares for it
(UNITS), also when two channels read one column. Every problem is reported at
once, naming the file, the line and the column (InputError: exit 2).

A path ending .parquet (pyarrow) or .h5 / .hdf5 (h5py) is read as columns instead (COLUMNAR):
a Parquet file's columns, or an HDF5 group's 1-D datasets (one per column, named by it, all of
one length; `group`, default the root). Numbers are integer or floating columns (null, or NaN,
is a gap); ISO 8601 times a text column (or Parquet timestamps). The same checks as a CSV's
follow (finite increasing time, units, gaps), each problem naming the file, the row (1-based)
and the column. Without the reader installed, InputError names the extra to install.
"""

import codecs
import csv
import importlib
import math
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path

import numpy as np

from ..errors import InputError, shown

UNITS = {"s": ("s", 1.0), "m": ("m", 1.0), "ft": ("m", 0.3048), "m/s": ("m/s", 1.0), "ft/s": ("m/s", 0.3048),
         "rad": ("rad", 1.0), "deg": ("rad", math.pi / 180), "rad/s": ("rad/s", 1.0),
         "deg/s": ("rad/s", math.pi / 180), "1": ("1", 1.0)}
"""Declared unit -> (SI unit, factor to SI)."""
TIME_UNITS = {"s": 1.0, "ms": 1e-3, "iso8601": 1.0}
"""A time column's unit -> its factor to seconds; iso8601: date-times (datetime.fromisoformat:
2026-12-24T10:15:30.125Z, with or without a UTC offset, all alike), whose zero must be given."""
FIRST = "first"
"""time.zero: the first sample's time."""
MAX_PROBLEMS = 20
"""At most this many bad cells are listed (then a count of the rest)."""
MAX_BYTES = 50_000_000
"""Largest reference file read (50 MB)."""
NUMBER = re.compile(r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
"""A number in a cell: ASCII digits only (Python's float() also takes '6_988.9' and other
scripts' digits, which a telemetry file does not mean)."""
BLANKS = " \t"
"""Stripped around a cell (ASCII blanks only, as the numbers)."""
COLUMNAR = {".parquet": "parquet", ".h5": "hdf5", ".hdf5": "hdf5"}
"""A file's suffix (any case) -> its columnar format; any other suffix is read as CSV."""
READERS = {"parquet": ("Parquet", "pyarrow", "parquet"), "hdf5": ("HDF5", "h5py", "hdf5")}
"""A columnar format -> (its name, the package that reads it, trajmatch's extra that installs it)."""
MAX_ROWS = 12_500_000
"""Most samples of a columnar file: what a CSV file of MAX_BYTES holds at its shortest lines
("0,0" and a newline); a compressed file can say more rows than its bytes."""


@dataclass(frozen=True)
class TelemetryTable:
    """The samples of a reference file in SI: times (n,), values (n, channels) with nan gaps, and
    where each sample is in the file (n,): a CSV file's line, a columnar file's row (row_word)."""

    path: Path
    times: np.ndarray = field(hash=False, compare=False)
    values: np.ndarray = field(hash=False, compare=False)
    lines: np.ndarray = field(hash=False, compare=False)
    row_word: str = "line"


@dataclass
class _Cells:
    """What a reader took from a file, before the shared checks: each wanted column's numbers in
    the file's units (nan: a gap or a bad cell, named in problems), an iso8601 time column's
    date-times, each sample's line or row, and how a message names a cell."""

    values: dict[str, list[float]]
    stamps: list
    rows: list[int]
    problems: list[str]
    place: Callable[[int, str], str]
    row_word: str = "line"


def file_format(path: Path) -> str:
    """csv, parquet or hdf5, by the path's suffix (COLUMNAR)."""
    return COLUMNAR.get(path.suffix.lower(), "csv")


def _text(path: Path) -> str:
    try:
        with open(path, "rb") as handle:
            data = handle.read(MAX_BYTES + 1)
    except OSError as error:
        raise InputError(path, [f"cannot read: {error.strerror or error}"]) from None
    if len(data) > MAX_BYTES:
        raise InputError(path, [f"larger than the {MAX_BYTES:,} byte limit of a reference file"])
    mark = len(codecs.BOM_UTF8) if data.startswith(codecs.BOM_UTF8) else 0
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as error:     # its offset counts from after the mark
        raise InputError(path, [f"not UTF-8 text ({error.reason} at byte {error.start + mark})"]) from None


def _split(line: str) -> list[str]:
    """The cells of one CSV line, quotes removed as the csv module reads them."""
    return next(csv.reader([line]), [])


def read_telemetry(path, time_column: str, time_unit: str, channels: Sequence[tuple[str, str]],
                   zero: float | str = 0.0, group: str = "/") -> TelemetryTable:
    """The time column (seconds from `zero`) and each channel, given as (column, declared unit),
    of a CSV, Parquet or HDF5 file (file_format), in SI. zero: a time in the column's unit (a
    number; for iso8601 a date-time text) or FIRST; group: an HDF5 file's group of columns."""
    path = Path(path)
    wanted = list(dict.fromkeys([time_column, *(column for column, _unit in channels)]))
    kind = file_format(path)
    if kind == "csv":
        cells = _csv_cells(path, wanted, time_column, time_unit)
    else:
        columns = _parquet_columns(path, wanted) if kind == "parquet" else _hdf5_columns(path, wanted, group)
        cells = _columnar_cells(columns, wanted, time_column, time_unit)
    return _checked(path, cells, time_column, time_unit, channels, zero)


def _csv_cells(path: Path, wanted: list[str], time_column: str, time_unit: str) -> _Cells:
    lines = _text(path).splitlines()
    numbered = [(i + 1, line) for i, line in enumerate(lines) if line.strip() and not line.lstrip().startswith("#")]
    if not numbered:
        raise InputError(path, ["no header line (the file has no data)"])
    header_line, header = numbered[0]
    names = [name.strip(BLANKS) for name in _split(header)]
    missing = [name for name in wanted if name not in names]
    if missing:
        raise InputError(path, [f"line {header_line}: no column {shown(name)} (columns: {', '.join(names)})"
                                for name in missing])
    index = {name: names.index(name) for name in wanted}
    cells = _Cells({name: [] for name in wanted}, [], [], [],
                   lambda row, name: f"line {row}, column {index[name] + 1} ({name})")
    for number, line in numbered[1:]:
        row = _split(line)
        if len(row) != len(names):
            cells.problems.append(f"line {number}: {len(row)} cells, the header has {len(names)}")
            continue
        cells.rows.append(number)
        for name in wanted:
            text = row[index[name]].strip(BLANKS)
            if name == time_column and time_unit == "iso8601":
                stamp, problem = _date_time(text)
                cells.stamps.append(stamp)
                value = math.nan
            else:
                value, problem = _cell(text, name == time_column)
            if problem:
                cells.problems.append(f"{cells.place(number, name)}: {problem}")
            cells.values[name].append(value)
    return cells


def _checked(path: Path, cells: _Cells, time_column: str, time_unit: str, channels: Sequence[tuple[str, str]],
             zero) -> TelemetryTable:
    """The checks every format shares: the times from zero, finite and strictly increasing, at most
    MAX_PROBLEMS problems listed; then each channel in SI."""
    problems = cells.problems
    times, zero_problem = _times(cells.values[time_column], cells.stamps, time_unit, zero)
    if zero_problem:
        problems.insert(0, zero_problem)
    for k in np.flatnonzero(np.diff(times) <= 0):
        problems.append(f"{cells.place(cells.rows[k + 1], time_column)}: time "
                        f"{times[k + 1]:g} s does not increase (previous {times[k]:g} s)")
    if problems:
        extra = [f"... and {len(problems) - MAX_PROBLEMS} more"] if len(problems) > MAX_PROBLEMS else []
        raise InputError(path, problems[:MAX_PROBLEMS] + extra)
    columns = [np.array(cells.values[column], dtype=float) * UNITS[unit][1] for column, unit in channels]
    table = np.column_stack(columns) if columns else np.zeros((len(times), 0))
    return TelemetryTable(path, times, table, np.array(cells.rows, dtype=int), cells.row_word)


def _reader(path: Path, kind: str):
    """The module that reads `kind` (READERS), or InputError naming the extra that installs it."""
    name, package, extra = READERS[kind]
    try:
        return importlib.import_module(package)
    except ImportError:
        raise InputError(path, [f"reading a {name} file needs {package}, which is not installed: "
                                f"pip install 'trajmatch[{extra}]' (or pip install {package})"]) from None


def _size_problem(path: Path) -> None:
    try:
        size = path.stat().st_size
    except OSError as error:
        raise InputError(path, [f"cannot read: {error.strerror or error}"]) from None
    if size > MAX_BYTES:
        raise InputError(path, [f"larger than the {MAX_BYTES:,} byte limit of a reference file"])


def _missing(path: Path, wanted: list[str], names: list[str], what: str) -> None:
    missing = [name for name in wanted if name not in names]
    if missing:
        raise InputError(path, [f"no column {shown(name)} ({what}: {', '.join(names) or 'none'})"
                                for name in missing])


def _too_many(path: Path, rows: int) -> None:
    if rows > MAX_ROWS:
        raise InputError(path, [f"{rows:,} rows, more than the {MAX_ROWS:,} of a reference file"])


def _parquet_columns(path: Path, wanted: list[str]) -> dict[str, tuple[str, list | np.ndarray]]:
    """Each wanted column of a Parquet file as (kind, values): ("number", float64 with nan for a
    null), ("text" or "date-time", a list with None for a null), or (its Arrow type, Nones)."""
    _size_problem(path)
    _reader(path, "parquet")
    import pyarrow as pa
    import pyarrow.compute as pc
    import pyarrow.parquet as pq

    try:
        metadata = pq.read_metadata(path)
        names = list(metadata.schema.to_arrow_schema().names)
        _missing(path, wanted, names, "columns")
        _too_many(path, metadata.num_rows)
        table = pq.read_table(path, columns=wanted)
    except (OSError, pa.ArrowException) as error:
        raise InputError(path, [f"cannot read as Parquet: {error}"]) from None
    columns: dict[str, tuple[str, list | np.ndarray]] = {}
    for name in wanted:
        column = table.column(name)
        kind = column.type
        if pa.types.is_integer(kind) or pa.types.is_floating(kind):
            values = pc.fill_null(column.cast(pa.float64()), math.nan).to_numpy()
            columns[name] = ("number", values)
        elif pa.types.is_string(kind) or pa.types.is_large_string(kind):
            columns[name] = ("text", column.to_pylist())
        elif pa.types.is_timestamp(kind):       # to microseconds: a datetime's resolution
            columns[name] = ("date-time", column.cast(pa.timestamp("us", kind.tz), safe=False).to_pylist())
        else:
            columns[name] = (str(kind), [None] * len(column))
    return columns


def _hdf5_columns(path: Path, wanted: list[str], group: str) -> dict[str, tuple[str, list | np.ndarray]]:
    """Each wanted column of an HDF5 file: a 1-D dataset of that name in `group`, as (kind, values)
    like _parquet_columns' (HDF5 has no null: NaN is a gap)."""
    _size_problem(path)
    h5py = _reader(path, "hdf5")
    try:
        with h5py.File(path, "r") as handle:
            node = handle.get(group)
            if not isinstance(node, h5py.Group):
                raise InputError(path, [f"no group {shown(group)} (groups: "
                                        f"{', '.join(_groups(handle, h5py)) or 'none'})"])
            names = [name for name, item in node.items() if isinstance(item, h5py.Dataset)]
            _missing(path, wanted, names, f"datasets in {group}")
            columns: dict[str, tuple[str, list | np.ndarray]] = {}
            for name in wanted:
                dataset = node[name]
                if dataset.ndim != 1:
                    raise InputError(path, [f"column {shown(name)}: a dataset of shape {dataset.shape}, "
                                            "not one value per sample (1-D)"])
                _too_many(path, dataset.shape[0])
                if h5py.check_string_dtype(dataset.dtype) is not None:
                    columns[name] = ("text", list(dataset.asstr()[()]))
                elif dataset.dtype.kind in "iuf":
                    columns[name] = ("number", np.asarray(dataset[()], dtype=np.float64))
                else:
                    columns[name] = (str(dataset.dtype), [None] * dataset.shape[0])
    except OSError as error:
        raise InputError(path, [f"cannot read as HDF5: {error}"]) from None
    return columns


def _groups(handle, h5py) -> list[str]:
    found: list[str] = ["/"]
    handle.visititems(lambda name, item: found.append(f"/{name}") if isinstance(item, h5py.Group) else None)
    return found


def _columnar_cells(columns: dict[str, tuple[str, list | np.ndarray]], wanted: list[str], time_column: str,
                    time_unit: str) -> _Cells:
    """A columnar file's columns checked cell by cell as a CSV's are (_cell's rules on numbers:
    finite or a gap; the time column complete), each problem naming its row and column."""
    n = len(columns[time_column][1])
    cells = _Cells({name: [] for name in wanted}, [], list(range(1, n + 1)), [],
                   lambda row, name: f"row {row}, column {name}", "row")
    iso = time_unit == "iso8601"
    for name in wanted:
        kind, values = columns[name]
        is_iso = iso and name == time_column
        expected = ("text", "date-time") if is_iso else ("number",)
        if kind not in expected:
            cells.problems.append(f"column {name}: {kind} values, not {'date-times' if is_iso else 'numbers'}")
            cells.values[name] = [math.nan] * n
            continue
        if len(values) != n:
            cells.problems.append(f"column {name}: {len(values)} values, the time column {time_column} has {n}")
            cells.values[name] = [math.nan] * n
            continue
        if is_iso:
            cells.stamps = [_stamp(cells, row, name, value) for row, value in enumerate(values, 1)]
            cells.values[name] = [math.nan] * n
            continue
        numbers = np.asarray(values, dtype=np.float64)
        bad = ~np.isfinite(numbers) if name == time_column else np.isinf(numbers)
        for k in np.flatnonzero(bad):
            problem = "the time is missing" if math.isnan(numbers[k]) else f"{float(numbers[k])} is not finite"
            cells.problems.append(f"{cells.place(int(k) + 1, name)}: {problem}")
        cells.values[name] = numbers.tolist()
    return cells


def _stamp(cells: _Cells, row: int, name: str, value) -> datetime | None:
    """A date-time cell: a datetime as it is, a text by _date_time; a problem named in cells."""
    if isinstance(value, datetime):
        return value
    if value is None:
        cells.problems.append(f"{cells.place(row, name)}: the time is missing")
        return None
    stamp, problem = _date_time(str(value).strip(BLANKS))
    if problem:
        cells.problems.append(f"{cells.place(row, name)}: {problem}")
    return stamp


def _times(values: list[float], stamps: list, unit: str, zero) -> tuple[np.ndarray, str]:
    """(seconds from zero, problem) of the time column's values (or, iso8601, its date-times)."""
    if unit == "iso8601":
        if zero == FIRST:
            origin = next((s for s in stamps if s is not None), None)
        else:
            origin, problem = _date_time(str(zero))
            if problem:
                return np.full(len(stamps), math.nan), f"time.zero: {problem}"
        try:
            return np.array([math.nan if s is None or origin is None else (s - origin).total_seconds()
                             for s in stamps], dtype=float), ""
        except TypeError:            # an offset on one side only
            return np.full(len(stamps), math.nan), ("time.zero and the time column must both carry a UTC "
                                                    "offset (e.g. Z) or neither")
    raw = np.array(values, dtype=float)
    origin = (raw[0] if len(raw) else 0.0) if zero == FIRST else float(zero)
    return (raw - origin) * TIME_UNITS[unit], ""


def _date_time(text: str) -> tuple[datetime | None, str]:
    """(date-time, problem) of an ISO 8601 cell; an offset-free one is read as it is."""
    try:
        return datetime.fromisoformat(text), ""
    except ValueError:
        return None, f"{shown(text)} is not an ISO 8601 date-time (e.g. 2026-12-24T10:15:30.125Z)"


def _cell(text: str, is_time: bool) -> tuple[float, str]:
    """(value, problem): an empty cell or nan is a gap (nan), except in the time column."""
    if text.lower() in ("", "nan"):
        return math.nan, "the time is missing" if is_time else ""
    if not NUMBER.fullmatch(text):
        return math.nan, f"{shown(text)} is not a number"
    value = float(text)
    if not math.isfinite(value):                # beyond the largest float (1e309)
        return math.nan, f"{shown(text)} is not finite"
    return value, ""
