"""Reference histories from CSV files: a time column and channel columns (docs/matching.md).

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
"""

import codecs
import csv
import math
import re
from collections.abc import Sequence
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


@dataclass(frozen=True)
class TelemetryTable:
    """The samples of a reference file in SI: times (n,), values (n, channels) with nan gaps, and
    the file's line of each sample (n,)."""

    path: Path
    times: np.ndarray = field(hash=False, compare=False)
    values: np.ndarray = field(hash=False, compare=False)
    lines: np.ndarray = field(hash=False, compare=False)


def si_unit(unit: str) -> tuple[str, float]:
    """(SI unit, factor) of a declared unit; KeyError if unknown."""
    return UNITS[unit]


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
                   zero: float | str = 0.0) -> TelemetryTable:
    """The time column (seconds from `zero`) and each channel, given as (column, declared unit),
    of a CSV file, in SI. zero: a time in the column's unit (a number; for iso8601 a date-time
    text) or FIRST."""
    path = Path(path)
    lines = _text(path).splitlines()
    numbered = [(i + 1, line) for i, line in enumerate(lines) if line.strip() and not line.lstrip().startswith("#")]
    if not numbered:
        raise InputError(path, ["no header line (the file has no data)"])
    header_line, header = numbered[0]
    names = [name.strip(BLANKS) for name in _split(header)]
    wanted = list(dict.fromkeys([time_column, *(column for column, _unit in channels)]))
    missing = [name for name in wanted if name not in names]
    if missing:
        raise InputError(path, [f"line {header_line}: no column {shown(name)} (columns: {', '.join(names)})"
                                for name in missing])
    index = {name: names.index(name) for name in wanted}
    values: dict[str, list[float]] = {name: [] for name in wanted}     # in the file's units
    problems: list[str] = []
    rows: list[int] = []
    stamps: list = []           # iso8601: each sample's date-time
    for number, line in numbered[1:]:
        cells = _split(line)
        if len(cells) != len(names):
            problems.append(f"line {number}: {len(cells)} cells, the header has {len(names)}")
            continue
        rows.append(number)
        for name in wanted:
            text = cells[index[name]].strip(BLANKS)
            if name == time_column and time_unit == "iso8601":
                stamp, problem = _date_time(text)
                stamps.append(stamp)
                value = math.nan
            else:
                value, problem = _cell(text, name == time_column)
            if problem:
                problems.append(f"line {number}, column {index[name] + 1} ({name}): {problem}")
            values[name].append(value)
    times, zero_problem = _times(values[time_column], stamps, time_unit, zero)
    if zero_problem:
        problems.insert(0, zero_problem)
    for k in np.flatnonzero(np.diff(times) <= 0):
        problems.append(f"line {rows[k + 1]}, column {index[time_column] + 1} ({time_column}): time "
                        f"{times[k + 1]:g} s does not increase (previous {times[k]:g} s)")
    if problems:
        extra = [f"... and {len(problems) - MAX_PROBLEMS} more"] if len(problems) > MAX_PROBLEMS else []
        raise InputError(path, problems[:MAX_PROBLEMS] + extra)
    columns = [np.array(values[column], dtype=float) * UNITS[unit][1] for column, unit in channels]
    table = np.column_stack(columns) if columns else np.zeros((len(times), 0))
    return TelemetryTable(path, times, table, np.array(rows, dtype=int))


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
