"""The scenario's `experiments:`: several flights matched by one design (docs/matching.md).

    experiments:
      - name: steep                       # unique
        initial_state: {flight_path_angle_deg: -30}   # over the top-level initial_state
        environment: {density_scale: 1.0}             # over the top-level environment
        reference: target                 # a vehicle component, flown from this state, or a file:
        weight: 1.0                       # J = sum_e weight_e J_e
      - name: flight_1
        reference:
          file: ../telemetry/flight_1.csv
          time: {column: t, unit: s}
          channels:                       # FMU output: its column, declared unit, noise sigma
            q: {column: q_meas, unit: deg/s, sigma: 0.01}
          window_s: [0.0, 12.0]           # optional: samples outside are ignored
      - name: flight_2                    # a .parquet or .h5 / .hdf5 file is read as columns
        reference: {file: ../telemetry/flight_2.h5, group: /flight, ...}   # group: HDF5 only

A file reference's residual is (y_c(t_k) - d_c,k) / sigma_c at its own sample
times (the candidate's outputs interpolated there, orchestrator.matching.experiments);
a component reference's is the method's sqrt(W_c q_n) (x_c - x~_c) on the grid.
Plain data, parsed once; the file is read here through orchestrator.io.telemetry.
SIGMA_RANGE and WEIGHT_RANGE keep r finite and well scaled; flight_problems holds
every experiment to what the experiment: settings can fly.
"""

import dataclasses
import math
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError, shown
from ..io.telemetry import FIRST, TIME_UNITS, UNITS, file_format, read_telemetry
from ..limits import MAX_COMMUNICATION_STEPS
from .parameters import FT
from .reader import MISSING, Reader

ESTIMATE = "estimate"
"""A channel's sigma that the fit estimates (the output-error relaxation: docs/matching.md)."""
SIGMA_RANGE = (1e-9, 1e9)
"""A channel's noise sigma, in its declared unit: 1/sigma^2 and the residual (y - d) / sigma stay
finite and well scaled (a difference of 1e8 over sigma 1e-9, squared and summed over a 50 MB file,
is below 1e50); finer than a ring-laser gyro's noise and coarser than any physical one."""
WEIGHT_RANGE = (1e-6, 1e6)
"""An experiment's weight w_e (J = sum w_e J_e): weights are relative, and a ratio of at most 1e12
(below 1 / double precision, 4.5e15) keeps every experiment's part of J and of the Fisher matrix."""
MIN_USED_SAMPLES = 2
"""Fewest samples used (finite, inside window_s) per channel: one point is no history (the
candidate is flown at least one step either way, for the spline to the samples)."""


@dataclass(frozen=True)
class Channel:
    """One reference channel: the FMU output it measures, its column, declared unit, sigma (SI)."""

    output: str
    column: str
    unit: str
    sigma: float
    estimated: bool = False     # sigma: estimate (the fit re-estimates it from its residuals)


SENSOR_TERMS = ("bias", "scale")
"""A channel's sensor error terms: measured = (1 + scale) y(t - time_offset) + bias + noise."""
TIME_OFFSET = "time_offset"
"""The file's time-tag offset (s): a sample tagged t was measured at t - time_offset (late tags: > 0)."""


@dataclass(frozen=True)
class SensorTerm:
    """One sensor error term: fixed at `value`, or free within `bounds` (SI), starting at `start`."""

    name: str                       # bias_<output>, scale_<output> or time_offset
    value: float = 0.0
    bounds: tuple[float, float] | None = None

    @property
    def free(self) -> bool:
        return self.bounds is not None

    @property
    def start(self) -> float:
        """The free term's start: the value in its bounds nearest to none (0)."""
        return min(max(0.0, self.bounds[0]), self.bounds[1]) if self.bounds else self.value


@dataclass(frozen=True)
class SensorModel:
    """A file's sensor errors (docs/matching.md, "Sensor errors"): per channel a bias and a scale
    factor, for the file a time-tag offset; each fixed or free. No term given: none."""

    terms: tuple[SensorTerm, ...] = ()

    def term(self, name: str) -> SensorTerm | None:
        return next((t for t in self.terms if t.name == name), None)

    def value(self, name: str, design: dict) -> float:
        """A term's value: the design's for a free one (its start when the design lacks it)."""
        t = self.term(name)
        if t is None:
            return 0.0
        return float(design.get(name, t.start)) if t.free else t.value

    @property
    def free(self) -> tuple[SensorTerm, ...]:
        return tuple(t for t in self.terms if t.free)

    def offsets(self) -> tuple[float, float]:
        """(smallest, largest) time offset the fit can reach (s)."""
        t = self.term(TIME_OFFSET)
        if t is None:
            return 0.0, 0.0
        return t.bounds if t.bounds else (t.value, t.value)


LOSSES = ("linear", "huber", "soft_l1", "cauchy")
"""A file reference's loss (orchestrator.matching.loss): linear is least squares."""
LOSS_SCALE_RANGE = (0.1, 100.0)
"""A robust loss's scale c, in sigma: below 0.1 every sample is an outlier; above 100 none is."""


@dataclass(frozen=True)
class Loss:
    """The loss of a file reference's residual: kind (LOSSES) and scale c (sigma units)."""

    kind: str = "linear"
    scale: float = 3.0

    @property
    def robust(self) -> bool:
        return self.kind != "linear"


@dataclass(frozen=True)
class FileReference:
    """Prescribed histories from a file: sample times (s) and values (SI, nan = gap) per channel."""

    path: Path
    channels: tuple[Channel, ...]
    times: np.ndarray = field(hash=False, compare=False, repr=False)
    values: np.ndarray = field(hash=False, compare=False, repr=False)    # (n_samples, n_channels)
    window: tuple[float, float] | None = None
    lines: np.ndarray | None = field(default=None, hash=False, compare=False, repr=False)  # each sample's line
    key: str = ""                   # the scenario key of the mapping (experiments[i].reference), for messages
    row_word: str = "line"          # what `lines` counts: a CSV file's lines, a columnar file's rows
    sensor: SensorModel = SensorModel()
    loss: Loss = Loss()

    def mask(self) -> np.ndarray:
        """(n_samples, n_channels) True where a sample is used: finite and inside the window."""
        used = np.isfinite(self.values)
        if self.window is not None:
            inside = (self.times >= self.window[0]) & (self.times <= self.window[1])
            used &= inside[:, None]
        return used


@dataclass(frozen=True)
class MatchExperiment:
    """One flight of the fit: its own start, environment, reference and weight."""

    name: str
    initial_state: Any              # orchestrator.config.scenario.InitialState
    environment: dict = field(hash=False)
    reference: str | FileReference  # a vehicle component's name, or a file
    weight: float = 1.0

    @property
    def from_file(self) -> bool:
        return isinstance(self.reference, FileReference)


def parse_file_reference(read: Reader, spec: dict, where: str, base: Path, outputs: dict | None
                         ) -> FileReference | None:
    """A `reference: {file: ...}` mapping; outputs: the FMU's {name: FmuVariable} (None: unchecked)."""
    read.unknown(spec, {"file", "group", "time", "channels", "window_s", "time_offset_s", "loss"}, where)
    path = read.path(spec, "file", f"{where}.file", base)
    group = _group(read, spec, where, path)
    time = read.section(spec, "time", f"{where}.time")
    read.unknown(time, {"column", "unit", "zero"}, f"{where}.time")
    time_column = read.string(time, "column", f"{where}.time.column", "t")
    time_unit = read.string(time, "unit", f"{where}.time.unit", "s", choices=tuple(TIME_UNITS))
    zero = _time_zero(read, time, f"{where}.time.zero", time_unit)
    section = read.section(spec, "channels", f"{where}.channels")
    if not section:
        read.problem(f"{where}.channels", "needs at least one channel")
    channels = _channels(read, section, where, outputs, time_column)
    sensor = _sensor(read, spec, section, where, channels)
    loss = _loss(read, spec.get("loss", "linear"), f"{where}.loss")
    window = _window(read, spec, where)
    if read.problems or not path.is_file():
        return None
    try:
        table = read_telemetry(path, time_column, time_unit, [(c.column, c.unit) for c in channels], zero, group)
    except InputError as error:
        for problem in error.problems:
            read.problem(f"{where}.file", f"{path}: {problem}")
        return None
    reference = FileReference(path, tuple(channels), table.times, table.values, window, table.lines, where,
                              table.row_word, sensor, loss)
    reference = dataclasses.replace(reference, channels=tuple(
        dataclasses.replace(c, sigma=first_noise_guess(reference, j)) if c.estimated else c
        for j, c in enumerate(channels)))
    _offset_problems(read, reference, where)
    for c, used in zip(channels, reference.mask().sum(axis=0), strict=True):
        if used < MIN_USED_SAMPLES:
            read.problem(f"{where}.channels.{c.output}", f"{path}: {used} usable sample{'' if used == 1 else 's'} "
                         f"(finite, inside window_s); a channel needs at least {MIN_USED_SAMPLES}")
    if len(table.times) and table.times[0] < 0:
        read.problem(where, f"{path}: times start at {table.times[0]:g} s; the flight starts at t = 0")
    return reference


def _group(read: Reader, spec: dict, where: str, path: Path) -> str:
    """group: an HDF5 file's group holding the columns (default "/", the root); HDF5 files only."""
    if "group" not in spec:
        return "/"
    group = read.string(spec, "group", f"{where}.group")
    if file_format(path) != "hdf5":
        read.problem(f"{where}.group", f"{shown(group)}: only an HDF5 file (.h5, .hdf5) has groups")
    return group


NOISE_GUESS_ORDER = 3
"""The difference order of an estimated sigma's first guess: the k-th differences of white noise
have variance C(2k, k) sigma^2 (20 for k = 3), and they cancel a signal's polynomial part to degree
k - 1, so a signal that changes fast between samples (the coning in v and w) inflates them far less
than first differences (34x on the shipped flight's v against 1.9x)."""


def first_noise_guess(reference: FileReference, j: int) -> float:
    """Where an estimated sigma starts (SI): the robust spread (1.4826 x the median absolute
    deviation, so wild points and a gap's jump count little) of the channel's NOISE_GUESS_ORDER-th
    differences over sqrt C(2k, k); the fit's relaxation then takes over; within SIGMA_RANGE."""
    used = reference.mask()[:, j]
    values = reference.values[used, j]
    k = NOISE_GUESS_ORDER
    guess = 1.0
    if len(values) > 2 * k:
        d = np.diff(values, k)
        guess = float(1.4826 * np.median(np.abs(d - np.median(d))) / math.sqrt(math.comb(2 * k, k)))
    return min(max(guess if math.isfinite(guess) and guess > 0 else 1.0, SIGMA_RANGE[0]), SIGMA_RANGE[1])


def _time_zero(read: Reader, time: dict, key: str, unit: str) -> float | str:
    """time.zero: where t = 0 is, in the time column's unit (a number), "first" (its first sample)
    or, for iso8601, a date-time text; required for iso8601, default 0 otherwise."""
    value = time.get("zero", MISSING)
    if value is MISSING:
        if unit == "iso8601":
            read.problem(key, 'ISO 8601 times need a time zero: a date-time (e.g. "2026-12-24T10:15:30Z") or first')
        return 0.0
    if value == FIRST:
        return FIRST
    if unit == "iso8601":
        if isinstance(value, datetime):        # YAML reads an unquoted date-time as one
            return value.isoformat()
        if not isinstance(value, str):
            read.problem(key, f"{shown(value)}: must be a date-time text or first")
            return FIRST
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        read.problem(key, f"{shown(value)}: must be a finite number (the time column's unit) or first")
        return 0.0
    return float(value)


def parse_weight(read: Reader, spec: dict, where: str) -> float:
    """An experiment's `weight` (default 1), in WEIGHT_RANGE."""
    return _ranged(read, spec, "weight", where, WEIGHT_RANGE, 1.0, "the stated range")


def flight_problems(flight, state, experiments: tuple[MatchExperiment, ...]) -> list[tuple[str, str]]:
    """(key path, reason) for each flight that the `experiment:` settings (flight, the scenario's
    Experiment) cannot fly from the top-level start (state) or the experiments'.

    Each start must be above experiment.stop.altitude_below_ft (a flight stops once its altitude
    is at or below it): with experiments:, each experiment's start (the top-level initial_state is
    only their base), else the top-level one. A file reference is flown to its last sample used,
    which must lie within experiment.max_time_s (what the step limit bounds)."""
    problems = []
    stop = flight.stop_altitude_m
    for e in experiments:
        if stop >= e.initial_state.altitude_m:
            problems.append(("experiment.stop.altitude_below_ft",
                             f"{stop / FT:.6g} must be below the start of experiment {e.name!r} "
                             f"(initial_state.altitude_ft {e.initial_state.altitude_m / FT:.6g})"))
        if isinstance(e.reference, FileReference):
            problems += _reach_problems(e.reference, flight)
    if not experiments and stop >= state.altitude_m:
        problems.append(("experiment.stop.altitude_below_ft", f"{stop / FT:.6g} must be below "
                         f"initial_state.altitude_ft ({state.altitude_m / FT:.6g})"))
    return problems


def _reach_problems(reference: FileReference, flight) -> list[tuple[str, str]]:
    used = np.flatnonzero(reference.mask().any(axis=1))
    if not len(used) or not reference.times[used[-1]] > flight.max_time:
        return []
    last = used[-1]
    line = f"{reference.row_word} {reference.lines[last]}: " if reference.lines is not None else ""
    return [(f"{reference.key}.file", f"{reference.path}: {line}the last sample used, t = "
             f"{reference.times[last]:g} s, is beyond experiment.max_time_s ({flight.max_time:g} s), the longest "
             f"flight (at most {MAX_COMMUNICATION_STEPS:,} steps of step_s): end window_s before it or raise "
             "max_time_s")]


def _ranged(read: Reader, data, key: str, where: str, bounds: tuple[float, float], default, note: str) -> float:
    """A finite number `key` of data in [bounds]; the note says what the range is in or for."""
    value = read.number(data, key, f"{where}.{key}", default)
    if math.isfinite(value) and not bounds[0] <= value <= bounds[1]:
        read.problem(f"{where}.{key}", f"{shown(value)} must be between {bounds[0]:g} and {bounds[1]:g} ({note})")
    return value


def _channels(read: Reader, section: dict, where: str, outputs: dict | None, time_column: str) -> list[Channel]:
    """The channels: mapping; each output checked against the FMU (an output, a convertible unit),
    in the FMU's order of its outputs (the order they are written in does not matter)."""
    channels = []
    for output, entry in section.items():
        at = f"{where}.channels.{output}"
        if not isinstance(entry, dict):
            read.problem(at, f"{shown(entry)} must be a mapping with column, unit and sigma")
            continue
        read.unknown(entry, {"column", "unit", "sigma", *SENSOR_TERMS}, at)
        unit = read.string(entry, "unit", f"{at}.unit", choices=tuple(UNITS))
        estimated = entry.get("sigma") == ESTIMATE
        sigma = math.nan if estimated else _ranged(read, entry, "sigma", at, SIGMA_RANGE, MISSING,
                                                    f"in its unit, {unit}, or {ESTIMATE}")
        column = read.string(entry, "column", f"{at}.column", output)
        if column and column == time_column:
            read.problem(f"{at}.column", f"{shown(column)} is the time column, not a channel's")
        variable = outputs.get(output) if outputs is not None else None
        if outputs is not None and (variable is None or variable.causality != "output"):
            read.problem(at, f"{shown(output)} is not an output of the FMU")
        elif variable is not None and unit in UNITS and UNITS[unit][0] != (variable.unit or "1"):
            read.problem(f"{at}.unit", f"{unit} does not convert to the output's unit {variable.unit}")
        channels.append(Channel(output, column, unit, sigma * UNITS.get(unit, ("", 1.0))[1], estimated))
    order = {name: i for i, name in enumerate(outputs or ())}
    # the FMU's output order, whatever the file's: the residual (and so the fit) cannot depend on it
    return sorted(channels, key=lambda c: (order.get(c.output, len(order)), c.output))


SCALE_RANGE = (-0.5, 0.5)
"""A scale factor's reach: a sensor that reads more than 50 % off is not a scale error to fit."""
OFFSET_RANGE = (-1.0, 1.0)
"""A time-tag offset's reach (s): beyond a second the tags are a different clock, not an offset."""


def _sensor(read: Reader, spec: dict, section: dict, where: str, channels: list[Channel]) -> SensorModel:
    """Each channel's bias (its declared unit) and scale (a fraction), and the file's time_offset_s:
    a number fixes a term, [lower, upper] frees it within those bounds."""
    terms = []
    for c in channels:
        given = section.get(c.output)
        entry: dict = given if isinstance(given, dict) else {}
        factor = UNITS.get(c.unit, ("", 1.0))[1]
        for kind in SENSOR_TERMS:
            if kind in entry:
                bounds = SCALE_RANGE if kind == "scale" else None
                term = _term(read, entry[kind], f"{kind}_{c.output}", f"{where}.channels.{c.output}.{kind}",
                             factor if kind == "bias" else 1.0, bounds)
                if term is not None:
                    terms.append(term)
    if "time_offset_s" in spec:
        term = _term(read, spec["time_offset_s"], TIME_OFFSET, f"{where}.time_offset_s", 1.0, OFFSET_RANGE)
        if term is not None:
            terms.append(term)
    return SensorModel(tuple(terms))


def _term(read: Reader, given, name: str, key: str, factor: float, reach: tuple[float, float] | None
          ) -> SensorTerm | None:
    """A number (fixed) or [lower, upper] (free; lower < upper), in the key's unit, within reach."""
    def number(v) -> bool:
        return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)

    pair = given if isinstance(given, list) and len(given) == 2 and all(number(v) for v in given) else None
    if not number(given) and (pair is None or pair[0] >= pair[1]):
        read.problem(key, f"{shown(given)} must be a number (fixed) or [lower, upper] with lower < upper (free)")
        return None
    values = [float(v) for v in (pair if pair is not None else [given])]
    if reach is not None and not all(reach[0] <= v <= reach[1] for v in values):
        read.problem(key, f"{shown(given)} must lie within [{reach[0]:g}, {reach[1]:g}]")
        return None
    if pair is not None:
        return SensorTerm(name, bounds=(values[0] * factor, values[1] * factor))
    return SensorTerm(name, value=values[0] * factor)


def _loss(read: Reader, given, key: str) -> Loss:
    """loss: a kind (LOSSES; scale 3 sigma), or {kind: ..., scale_sigma: c}."""
    spec = {"kind": given} if isinstance(given, str) else given
    if not isinstance(spec, dict):
        read.problem(key, f"{shown(given)} must be one of {', '.join(LOSSES)} or {{kind: ..., scale_sigma: c}}")
        return Loss()
    read.unknown(spec, {"kind", "scale_sigma"}, key)
    kind = read.string(spec, "kind", f"{key}.kind", "linear", choices=LOSSES)
    scale = _ranged(read, spec, "scale_sigma", key, LOSS_SCALE_RANGE, Loss.scale, "in sigma")
    return Loss(kind, scale)


def _offset_problems(read: Reader, reference: FileReference, where: str) -> None:
    """A time offset that would need the flight before t = 0: the first sample used, moved by the
    largest offset, must not come before the start."""
    largest = reference.sensor.offsets()[1]
    used = np.flatnonzero(reference.mask().any(axis=1))
    if largest > 0 and len(used) and reference.times[used[0]] - largest < 0:
        read.problem(f"{where}.time_offset_s", f"an offset up to {largest:g} s needs the flight "
                     f"{largest - reference.times[used[0]]:g} s before its start (the first sample used is at "
                     f"{reference.times[used[0]]:g} s): start window_s at {largest:g} s or more, or lower the bound")


def _window(read: Reader, spec: dict, where: str) -> tuple[float, float] | None:
    """window_s: [start, end], two finite numbers (s), start < end; None when not given."""
    if "window_s" not in spec:
        return None
    pair = spec["window_s"]
    if (not isinstance(pair, list) or len(pair) != 2
            or not all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in pair)
            or pair[0] >= pair[1]):
        read.problem(f"{where}.window_s", f"{shown(pair)} must be [start, end] in s: finite numbers, start < end")
        return None
    return (float(pair[0]), float(pair[1]))
