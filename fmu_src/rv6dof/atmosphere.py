"""Tabulated atmospheres: US Standard Atmosphere 1976 (0 to 1000 km, shipped) or any table file.

Source: U.S. Standard Atmosphere, 1976 (NOAA-S/T 76-1562, NASA-TM-X-74335) as
computed by the ussa1976 package, tabulated on a uniform geometric-altitude
grid by scripts/generate_atmosphere_table.py into models/atmosphere/us1976.csv.
Mean free path lambda = sqrt(2) / (2 pi sigma^2 n), sigma = 3.65e-10 m.

Pure Python floats and `math` only (no numpy): the lookups run in the FMU's
inner loop, where per-call overhead dominates. Density and mean free path are
interpolated in their logarithm, temperature and speed of sound directly, all
by monotone cubic Hermite (C1, `rv6dof.interpolation`); on the shipped 250 m
grid this is within 0.1 % of ussa1976.

`density_and_log10_mean_free_path` is the lookup of the equations of motion:
only the two values they need, and log10 lambda directly (it is linear in the
stored log, so no exp/log round trip). `eom_air_lookup` gives that lookup for
any atmosphere object, deriving it from `at` when the object has no own.
"""

import csv
import io
import math
from math import exp
from pathlib import Path

from .interpolation import cubic_segments, grid_coordinate
from .table_file import read_table_bytes

COLUMNS = (
    "altitude_m",
    "temperature_K",
    "pressure_Pa",
    "density_kg_m3",
    "speed_of_sound_m_s",
    "mean_free_path_m",
    "number_density_m3",
    "molar_mass_kg_mol",
)
"""Columns a table file may have, in SI units (altitude geometric, m); us1976.csv has all."""
REQUIRED_COLUMNS = ("altitude_m", "density_kg_m3", "temperature_K", "speed_of_sound_m_s", "mean_free_path_m")
"""Columns every table file must have (in any order): what the model reads."""

_SPACING_RTOL = 1e-6  # allowed deviation of an altitude from h0 + i*dh, in dh
_MAX_REPORTED = 20
_LOG10_E = 1.0 / math.log(10.0)
_LOG10_MFP_WITHOUT_AIR = 99.0  # see _LookupFromAt


class AtmosphereTableError(ValueError):
    """A malformed atmosphere table; the message names file, line and column."""


def _grid_problem(altitude_m):
    """(row index, message) for the first non-uniform/non-increasing altitude, or None."""
    n = len(altitude_m) - 1
    if n < 1:
        return 0, f"need at least 2 rows, got {n + 1}"
    h0 = altitude_m[0]
    dh = (altitude_m[-1] - h0) / n
    for i in range(1, n + 1):
        if not altitude_m[i] > altitude_m[i - 1]:
            return i, f"altitude {altitude_m[i]!r} m does not increase from {altitude_m[i - 1]!r} m"
    for i in range(1, n + 1):
        expected = h0 + i * dh
        if abs(altitude_m[i] - expected) > _SPACING_RTOL * dh:
            return i, f"altitude {altitude_m[i]!r} m breaks uniform spacing {dh!r} m (expected {expected!r} m)"
    return None


class AtmosphereTable:
    """Atmosphere on a uniform altitude grid with O(1) interpolation.

    Construct from columns (SI, equal length, altitude uniform and increasing,
    other values > 0) or with `load_atmosphere_table`. Outside the grid the
    values are clamped to the nearest edge (the FMU stops below 0 m itself).
    """

    altitude_m: tuple[float, ...]           # the columns, set from the constructor's (SI)
    density_kg_m3: tuple[float, ...]
    temperature_K: tuple[float, ...]
    speed_of_sound_m_s: tuple[float, ...]
    mean_free_path_m: tuple[float, ...]

    __slots__ = (
        "altitude_m",
        "density_kg_m3",
        "temperature_K",
        "speed_of_sound_m_s",
        "mean_free_path_m",
        "_at_lookup",
        "_eom_lookup",
    )

    def __init__(self, *, altitude_m, density_kg_m3, temperature_K, speed_of_sound_m_s, mean_free_path_m):
        columns = {
            "altitude_m": tuple(map(float, altitude_m)),
            "density_kg_m3": tuple(map(float, density_kg_m3)),
            "temperature_K": tuple(map(float, temperature_K)),
            "speed_of_sound_m_s": tuple(map(float, speed_of_sound_m_s)),
            "mean_free_path_m": tuple(map(float, mean_free_path_m)),
        }
        h = columns["altitude_m"]
        for name, values in columns.items():
            if len(values) != len(h):
                raise AtmosphereTableError(f"column {name!r} has {len(values)} values, altitude_m has {len(h)}")
            if name != "altitude_m" and not all(v > 0.0 and math.isfinite(v) for v in values):
                raise AtmosphereTableError(f"column {name!r} has a value that is not finite and > 0")
        problem = _grid_problem(h)
        if problem is not None:
            raise AtmosphereTableError(f"row {problem[0]}, column 'altitude_m': {problem[1]}")
        for name, values in columns.items():
            setattr(self, name, values)

        n = len(h) - 1
        dh = (h[-1] - h[0]) / n
        log_rho = cubic_segments([math.log(v) for v in self.density_kg_m3])
        log_mfp = cubic_segments([math.log(v) for v in self.mean_free_path_m])
        temperature = cubic_segments(self.temperature_K)
        sound = cubic_segments(self.speed_of_sound_m_s)
        # Per interval: the cubics of ln rho, T, a and ln lambda (see `at`).
        at_coef = tuple(r + t + a + m for r, t, a, m in zip(log_rho, temperature, sound, log_mfp, strict=True))
        # Equations of motion: ln rho and log10 lambda (the ln cubic times log10 e).
        eom_coef = tuple(r + tuple(c * _LOG10_E for c in m) for r, m in zip(log_rho, log_mfp, strict=True))
        self._at_lookup = (h[0], dh, float(n), at_coef)
        self._eom_lookup = (h[0], dh, float(n), eom_coef)

    @property
    def spacing_m(self):
        """Altitude step of the grid [m]."""
        return self._at_lookup[1]

    def at(self, altitude_m):
        """(density kg/m^3, temperature K, speed of sound m/s, mean free path m) at altitude_m [m].

        Geometric altitude; clamped to the table's range (NaN reads as the bottom).
        """
        h0, dh, x_top, coef = self._at_lookup
        i, f = grid_coordinate((altitude_m - h0) / dh, x_top)
        r0, r1, r2, r3, t0, t1, t2, t3, a0, a1, a2, a3, m0, m1, m2, m3 = coef[i]
        return (exp(r0 + f * (r1 + f * (r2 + f * r3))), t0 + f * (t1 + f * (t2 + f * t3)),
                a0 + f * (a1 + f * (a2 + f * a3)), exp(m0 + f * (m1 + f * (m2 + f * m3))))

    def density(self, altitude_m):
        """Density [kg/m^3] at geometric altitude_m [m], clamped to the table's range."""
        return self.density_and_log10_mean_free_path(altitude_m)[0]

    def density_and_log10_mean_free_path(self, altitude_m):
        """(density kg/m^3, log10 of mean free path in m) at altitude_m [m], clamped.

        The same interpolation as `at` (log10 lambda is the ln lambda cubic times log10 e).
        """
        h0, dh, x_top, coef = self._eom_lookup
        i, f = grid_coordinate((altitude_m - h0) / dh, x_top)
        r0, r1, r2, r3, m0, m1, m2, m3 = coef[i]
        return exp(r0 + f * (r1 + f * (r2 + f * r3))), m0 + f * (m1 + f * (m2 + f * m3))

    def __repr__(self):
        h = self.altitude_m
        return f"AtmosphereTable({len(h)} rows, {h[0]:g} to {h[-1]:g} m every {self.spacing_m:g} m)"


def eom_air_lookup(atmosphere):
    """altitude_m -> (density kg/m^3, log10 mean free path in m) for `atmosphere`.

    Its own `density_and_log10_mean_free_path` when it has one (AtmosphereTable),
    else one derived from its `at(h)` (e.g. the closed-form atmospheres).
    """
    own = getattr(atmosphere, "density_and_log10_mean_free_path", None)
    return own if own is not None else _LookupFromAt(atmosphere)


class _LookupFromAt:
    """(rho, log10 lambda) from `at(h)`; lambda <= 0 reads as log10 lambda = 99 (beyond any Kn table).

    A class rather than a closure so that a FlightModel holding it still pickles.
    """

    __slots__ = ("atmosphere",)

    def __init__(self, atmosphere):
        self.atmosphere = atmosphere

    def __call__(self, altitude_m):
        rho, _temperature, _a, mean_free_path = self.atmosphere.at(altitude_m)
        return rho, math.log10(mean_free_path) if mean_free_path > 0.0 else _LOG10_MFP_WITHOUT_AIR


def _fail(path, problems):
    """Raise one AtmosphereTableError listing problems (the first _MAX_REPORTED)."""
    shown = problems[:_MAX_REPORTED]
    if len(problems) > _MAX_REPORTED:
        shown.append(f"... and {len(problems) - _MAX_REPORTED} more")
    raise AtmosphereTableError(f"{path}: {len(problems)} problem(s):\n  " + "\n  ".join(shown))


def _parse_cell(text, name, line, problems):
    """float(text), or NaN after appending a problem; non-altitude values must be > 0."""
    try:
        value = float(text)
    except ValueError:
        problems.append(f"line {line}, column {name!r}: {text!r} is not a number")
        return math.nan
    if not math.isfinite(value):
        problems.append(f"line {line}, column {name!r}: {text!r} is not finite")
    elif name != "altitude_m" and value <= 0.0:
        problems.append(f"line {line}, column {name!r}: {text!r} is not > 0")
    return value


def _header_problem(fields) -> str | None:
    """Why a header row is not a set of COLUMNS holding REQUIRED_COLUMNS, or None."""
    unknown = [name for name in fields if name not in COLUMNS]
    missing = [name for name in REQUIRED_COLUMNS if name not in fields]
    repeated = sorted({name for name in fields if fields.count(name) > 1})
    if unknown or missing or repeated:
        parts = ([f"unknown column(s) {', '.join(map(repr, unknown))}"] if unknown else []) + (
            [f"missing column(s) {', '.join(missing)}"] if missing else []) + (
            [f"repeated column(s) {', '.join(repeated)}"] if repeated else [])
        return (f"header {','.join(fields)!r}: {'; '.join(parts)} (required: {', '.join(REQUIRED_COLUMNS)}; "
                f"optional: {', '.join(c for c in COLUMNS if c not in REQUIRED_COLUMNS)})")
    return None


def load_atmosphere_table(path):
    """Read and validate a table CSV (rv6dof.table_file's file checks); `#` lines are comments.

    The header row names REQUIRED_COLUMNS and any of the other COLUMNS, in any
    order. All problems found (header, unparsable, non-finite or non-positive
    values, non-increasing or non-uniform altitudes) are reported in one
    AtmosphereTableError naming the file, line and column.
    """
    path = Path(path)
    problems = []
    header_line = None
    header: tuple[str, ...] = COLUMNS
    lines = []  # file line of each data row
    columns: dict[str, list[float]] = {}
    reader = csv.reader(io.StringIO(read_table_bytes(path).decode("utf-8"), newline=""))
    for fields in reader:
        fields = [f.strip() for f in fields]
        if not any(fields) or fields[0].startswith("#"):
            continue
        if header_line is None:
            header_line = reader.line_num
            problem = _header_problem(fields)
            if problem:
                _fail(path, [f"line {header_line}: {problem}"])
            header = tuple(fields)
            columns = {name: [] for name in header}
            continue
        lines.append(reader.line_num)
        if len(fields) != len(header):
            problems.append(f"line {reader.line_num}: expected {len(header)} fields, got {len(fields)}")
            for values in columns.values():
                values.append(math.nan)  # keeps rows aligned; skips the grid check
            continue
        for name, text in zip(header, fields, strict=True):
            columns[name].append(_parse_cell(text, name, reader.line_num, problems))
    if header_line is None:
        _fail(path, ["no header row"])
    altitude = columns["altitude_m"]
    if all(map(math.isfinite, altitude)):
        grid = _grid_problem(altitude)
        if grid is not None:
            where = f"line {lines[grid[0]]}, column 'altitude_m'" if lines else f"after line {header_line}"
            problems.append(f"{where}: {grid[1]}")
    if problems:
        _fail(path, problems)
    return AtmosphereTable(
        altitude_m=altitude,
        density_kg_m3=columns["density_kg_m3"],
        temperature_K=columns["temperature_K"],
        speed_of_sound_m_s=columns["speed_of_sound_m_s"],
        mean_free_path_m=columns["mean_free_path_m"],
    )
