"""Aerodynamic coefficient tables: the `trajmatch-aero` database format.

The format is documented in docs/aero_database.md. Coefficients are tabulated
on a uniform grid of total angle of attack (0-180 deg) and log10 Knudsen
number, and interpolated bilinearly. The lookup is pure Python on purpose: it
runs four times per RK4 step inside the FMU, where numpy's per-call overhead
on scalars would dominate.
"""

import json
from dataclasses import dataclass, field
from math import cos, floor, isfinite, pi, sin
from pathlib import Path

FORMAT_NAME = "trajmatch-aero"
FORMAT_VERSION = 1
COEFFICIENTS = ("C_A", "C_N", "C_m", "C_mq", "C_lp", "C_l0")
REQUIRED_COEFFICIENTS = COEFFICIENTS[:5]
_DEG = 180.0 / pi


class AeroDatabaseError(ValueError):
    """A database file or dict that does not follow the format; the message names the field."""


@dataclass(frozen=True, slots=True)
class AeroTable:
    """Interpolating view of one database.

    area (m^2), ref_length d (m), moment_station (m behind the nose, the point
    of C_m, C_mq, C_lp), knudsen_length (m, Kn = lambda / knudsen_length),
    vehicle_length L (m, for the static margin).
    """

    name: str
    area: float
    ref_length: float
    moment_station: float
    knudsen_length: float
    vehicle_length: float
    alpha0_deg: float
    dalpha_deg: float
    n_alpha: int
    log_kn0: float
    dlog_kn: float
    n_kn: int
    nodes: tuple = field(repr=False)  # nodes[i_kn][i_alpha] = (C_A, C_N, C_m, C_mq, C_lp, C_l0)
    cells: tuple = field(init=False, repr=False)  # per grid cell: 6 values, 6 alpha slopes, 6 Kn slopes, 6 twists
    _grid: tuple = field(init=False, repr=False, compare=False)  # what `coefficients` reads, in one tuple

    def __post_init__(self):
        cells = _bilinear_cells(self.nodes)
        object.__setattr__(self, "cells", cells)
        object.__setattr__(self, "_grid", (self.alpha0_deg, self.dalpha_deg, self.n_alpha - 2,
                                           self.log_kn0, self.dlog_kn, self.n_kn - 2,
                                           self.n_alpha - 1, cells))

    def coefficients(self, alpha_rad: float, log10_kn: float) -> tuple[float, ...]:
        """(C_A, C_N, C_m, C_mq, C_lp, C_l0) at total angle of attack alpha (rad) and log10 Kn.

        Bilinear in (alpha, log10 Kn). Beyond the Kn axis the edge row is used;
        alpha is clipped to [0, 180] deg.
        """
        alpha0_deg, dalpha_deg, last_a, log_kn0, dlog_kn, last_k, cells_per_row, cells = self._grid
        fa = (alpha_rad * _DEG - alpha0_deg) / dalpha_deg
        if fa <= 0.0:
            ia, ta = 0, 0.0
        else:
            ia = floor(fa)  # fa > 0: as int(fa), and cheaper in CPython
            if ia > last_a:
                ia, ta = last_a, 1.0
            else:
                ta = fa - ia
        fk = (log10_kn - log_kn0) / dlog_kn
        if fk <= 0.0:
            ik, tk = 0, 0.0
        else:
            ik = floor(fk)
            if ik > last_k:
                ik, tk = last_k, 1.0
            else:
                tk = fk - ik
        (c0, c1, c2, c3, c4, c5, a0, a1, a2, a3, a4, a5,
         k0, k1, k2, k3, k4, k5, t0, t1, t2, t3, t4, t5) = cells[ik * cells_per_row + ia]
        return (c0 + ta * a0 + tk * (k0 + ta * t0), c1 + ta * a1 + tk * (k1 + ta * t1),
                c2 + ta * a2 + tk * (k2 + ta * t2), c3 + ta * a3 + tk * (k3 + ta * t3),
                c4 + ta * a4 + tk * (k4 + ta * t4), c5 + ta * a5 + tk * (k5 + ta * t5))

    @property
    def first_alpha_rad(self) -> float:
        """The first alpha node above zero (rad): where x_cp is taken at alpha = 0."""
        return (self.alpha0_deg + self.dalpha_deg) / _DEG


def _bilinear_cells(nodes) -> tuple:
    """Per cell (row-major over Kn then alpha) the bilinear form
    f = f00 + ta (f01 - f00) + tk [(f10 - f00) + ta (f00 - f01 - f10 + f11)]."""
    cells = []
    for row0, row1 in zip(nodes[:-1], nodes[1:]):
        for f00, f01, f10, f11 in zip(row0[:-1], row0[1:], row1[:-1], row1[1:]):
            cells.append(tuple(f00) + tuple(b - a for a, b in zip(f00, f01))
                         + tuple(c - a for a, c in zip(f00, f10))
                         + tuple(a - b - c + d for a, b, c, d in zip(f00, f01, f10, f11)))
    return tuple(cells)


def _uniform_axis(values, key: str, problems: list[str]) -> tuple[float, float, int] | None:
    """(first, spacing, count) of a uniform increasing axis, or None with a problem noted."""
    if not isinstance(values, list) or len(values) < 2:
        problems.append(f"{key}: must be a list of at least 2 numbers")
        return None
    if not all(isinstance(v, (int, float)) and not isinstance(v, bool) and isfinite(v) for v in values):
        problems.append(f"{key}: every entry must be a finite number")
        return None
    step = (values[-1] - values[0]) / (len(values) - 1)
    if step <= 0:
        problems.append(f"{key}: must increase (first {values[0]!r}, last {values[-1]!r})")
        return None
    for i, v in enumerate(values):
        if abs(v - (values[0] + i * step)) > 1e-9 * max(1.0, abs(v)) + 1e-9 * step:
            problems.append(f"{key}[{i}]: {v!r} breaks the uniform spacing {step!r}")
            return None
    return float(values[0]), float(step), len(values)


def _positive(section: dict, key: str, path: str, problems: list[str],
              allow_zero: bool = False) -> float:
    value = section.get(key) if isinstance(section, dict) else None
    if (not isinstance(value, (int, float)) or isinstance(value, bool) or not isfinite(value)
            or value < 0 or (value == 0 and not allow_zero)):
        problems.append(f"{path}.{key}: {value!r} must be a number {'>=' if allow_zero else '>'} 0")
        return float("nan")
    return float(value)


def aero_table_from_dict(data: dict, source: str = "<database>") -> AeroTable:
    """Check a database dict against the format and build its AeroTable.

    Raises AeroDatabaseError listing every problem found, each prefixed by `source`.
    """
    problems: list[str] = []
    if not isinstance(data, dict):
        raise AeroDatabaseError(f"{source}: top level must be a JSON object")
    if data.get("format") != FORMAT_NAME:
        problems.append(f"format: {data.get('format')!r} must be {FORMAT_NAME!r}")
    if data.get("version") != FORMAT_VERSION:
        problems.append(f"version: {data.get('version')!r} must be {FORMAT_VERSION}")
    reference = data.get("reference")
    geometry = data.get("geometry")
    area = _positive(reference, "area_m2", "reference", problems)
    ref_length = _positive(reference, "length_m", "reference", problems)
    # A moment point at the nose tip (station 0) is valid, as in the generator's check.
    moment_station = _positive(reference, "moment_station_m", "reference", problems, allow_zero=True)
    knudsen_length = _positive(reference, "knudsen_length_m", "reference", problems)
    vehicle_length = _positive(geometry, "length_m", "geometry", problems)
    axes = data.get("axes") if isinstance(data.get("axes"), dict) else {}
    alpha_axis = _uniform_axis(axes.get("alpha_total_deg"), "axes.alpha_total_deg", problems)
    kn_axis = _uniform_axis(axes.get("log10_knudsen"), "axes.log10_knudsen", problems)
    if alpha_axis and (abs(alpha_axis[0]) > 1e-9 or
                       abs(alpha_axis[0] + alpha_axis[1] * (alpha_axis[2] - 1) - 180.0) > 1e-6):
        problems.append("axes.alpha_total_deg: must run from 0 to 180 deg")
    coefficients = data.get("coefficients")
    if not isinstance(coefficients, dict):
        problems.append("coefficients: missing or not an object")
        coefficients = {}
    shape = (kn_axis[2], alpha_axis[2]) if alpha_axis and kn_axis else None
    grids = {}
    for name in COEFFICIENTS:
        grid = coefficients.get(name)
        if grid is None and name not in REQUIRED_COEFFICIENTS:
            continue
        if grid is None:
            problems.append(f"coefficients.{name}: missing")
        elif shape is not None:
            grids[name] = _check_grid(grid, shape, f"coefficients.{name}", problems)
    if problems:
        raise AeroDatabaseError(f"{source}: " + f"\n{source}: ".join(problems))
    zero_row = [[0.0] * shape[1] for _ in range(shape[0])]
    columns = [grids.get(name, zero_row) for name in COEFFICIENTS]
    nodes = tuple(
        tuple(tuple(column[ik][ia] for column in columns) for ia in range(shape[1]))
        for ik in range(shape[0])
    )
    return AeroTable(
        name=str(data.get("name", source)), area=area, ref_length=ref_length,
        moment_station=moment_station, knudsen_length=knudsen_length,
        vehicle_length=vehicle_length,
        alpha0_deg=alpha_axis[0], dalpha_deg=alpha_axis[1], n_alpha=alpha_axis[2],
        log_kn0=kn_axis[0], dlog_kn=kn_axis[1], n_kn=kn_axis[2], nodes=nodes,
    )


def _check_grid(grid, shape, key, problems):
    rows, cols = shape
    if not isinstance(grid, list) or len(grid) != rows:
        problems.append(f"{key}: must have {rows} rows (one per log10_knudsen value)")
        return None
    for i, row in enumerate(grid):
        if not isinstance(row, list) or len(row) != cols:
            problems.append(f"{key}[{i}]: must have {cols} entries (one per alpha_total_deg value)")
            return None
        for j, v in enumerate(row):
            if not isinstance(v, (int, float)) or isinstance(v, bool) or not isfinite(v):
                problems.append(f"{key}[{i}][{j}]: {v!r} is not a finite number")
                return None
    return [[float(v) for v in row] for row in grid]


def load_aero_database(path) -> AeroTable:
    """Read and check a database JSON file (see docs/aero_database.md)."""
    path = Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise AeroDatabaseError(f"{path}: aero database file not found") from None
    except (OSError, UnicodeDecodeError) as error:
        raise AeroDatabaseError(f"{path}: cannot read aero database: {error}") from None
    except json.JSONDecodeError as error:
        raise AeroDatabaseError(f"{path}: not valid JSON: {error}") from None
    return aero_table_from_dict(data, source=str(path))


def analytic_database(*, C_A0: float, C_Na: float, C_ma: float, C_mq: float = 0.0,
                      C_lp: float = 0.0, C_l0: float = 0.0, area: float = 0.19635,
                      ref_length: float = 0.5, moment_station: float = 0.91,
                      vehicle_length: float = 1.52, dalpha_deg: float = 0.5) -> dict:
    """A synthetic database with Kn-independent coefficients, for tests and what-if runs.

    C_A = C_A0 cos(alpha), C_N = C_Na sin(alpha), C_m = C_ma sin(alpha), so the
    slopes at alpha = 0 are C_Na and C_ma (per rad); C_mq, C_lp, C_l0 constant.
    """
    n_alpha = int(round(180.0 / dalpha_deg)) + 1
    alphas = [i * 180.0 / (n_alpha - 1) for i in range(n_alpha)]
    log_kn = [-6.0, 6.0]

    def grid(fn):
        return [[fn(a / _DEG) for a in alphas] for _ in log_kn]

    return {
        "format": FORMAT_NAME, "version": FORMAT_VERSION,
        "name": "analytic test database",
        "geometry": {"length_m": vehicle_length},
        "reference": {"area_m2": area, "length_m": ref_length,
                      "moment_station_m": moment_station, "knudsen_length_m": ref_length},
        "axes": {"alpha_total_deg": alphas, "log10_knudsen": log_kn},
        "coefficients": {
            "C_A": grid(lambda a: C_A0 * cos(a)),
            "C_N": grid(lambda a: C_Na * sin(a)),
            "C_m": grid(lambda a: C_ma * sin(a)),
            "C_mq": grid(lambda a: C_mq),
            "C_lp": grid(lambda a: C_lp),
            "C_l0": grid(lambda a: C_l0),
        },
        "assumptions": ["synthetic: coefficients independent of Knudsen number"],
    }
