"""Aerodynamic coefficient tables: the `trajmatch-aero` database format.

The format is documented in docs/aero_database.md and checked by one function,
`problems`, which every reader calls (the FMU's loader here and the database
tools of `orchestrator.aero`). Coefficients are tabulated on a uniform grid of
total angle of attack (0-180 deg) and log10 Knudsen number and interpolated by
a C1 bicubic Hermite surface (`rv6dof.interpolation`). The lookup is pure
Python on purpose: it runs four times per RK4 step inside the FMU, where
numpy's per-call overhead on scalars would dominate.
"""

import json
from dataclasses import dataclass, field
from math import cos, isfinite, pi, sin
from pathlib import Path

from .interpolation import grid_coordinate, hermite_nodes, hermite_weights
from .table_file import TableFileError, read_table_bytes

FORMAT_NAME = "trajmatch-aero"
FORMAT_VERSION = 1
COEFFICIENTS = ("C_A", "C_N", "C_m", "C_mq", "C_lp", "C_l0")
REQUIRED_COEFFICIENTS = COEFFICIENTS[:5]
ZERO_TOLERANCE = 1e-6
"""|C_N| allowed at alpha_total 0 and 180 deg (the generator writes 1e-7 digits)."""
COEFFICIENT_LIMIT = 1.0e4
"""Largest |coefficient| accepted: far beyond any real vehicle, small enough that
no load can overflow."""
ROLL_DAMPING_TOLERANCE = 1e-9
"""Largest C_lp accepted (roll damping must not feed the spin)."""
_DEG = 180.0 / pi
_MAX_PROBLEMS = 50


class AeroDatabaseError(ValueError):
    """A database file or dict that does not follow the format; the message names the field."""


@dataclass(frozen=True, slots=True)
class AeroTable:
    """Interpolating view of one checked database.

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
    grids: tuple = field(repr=False)  # grids[c][i_kn][i_alpha], c over COEFFICIENTS
    _lookup: tuple = field(init=False, repr=False, compare=False)  # what `coefficients` reads

    def __post_init__(self):
        per_coefficient = [hermite_nodes(grid) for grid in self.grids]
        # nodes[k * n_alpha + a]: per coefficient one (f, f_a, f_k, f_ak)
        nodes = tuple(zip(*per_coefficient, strict=True))
        object.__setattr__(self, "_lookup", (
            self.alpha0_deg, self.dalpha_deg, float(self.n_alpha - 1),
            self.log_kn0, self.dlog_kn, float(self.n_kn - 1), self.n_alpha, nodes))

    def coefficients(self, alpha_rad: float, log10_kn: float) -> tuple[float, ...]:
        """(C_A, C_N, C_m, C_mq, C_lp, C_l0) at total angle of attack alpha (rad) and log10 Kn.

        Bicubic Hermite in (alpha, log10 Kn), C1 everywhere. Beyond the Kn axis
        the edge row is used; alpha is clamped to [0, 180] deg.
        """
        alpha0_deg, dalpha_deg, alpha_top, log_kn0, dlog_kn, kn_top, row, nodes = self._lookup
        ia, ta = grid_coordinate((alpha_rad * _DEG - alpha0_deg) / dalpha_deg, alpha_top)
        ik, tk = grid_coordinate((log10_kn - log_kn0) / dlog_kn, kn_top)
        a0, a1, b0, b1 = hermite_weights(ta)
        k0, k1, l0, l1 = hermite_weights(tk)
        j = ik * row + ia
        return tuple(
            k0 * (a0 * f00 + a1 * f01 + b0 * s00 + b1 * s01)
            + k1 * (a0 * f10 + a1 * f11 + b0 * s10 + b1 * s11)
            + l0 * (a0 * d00 + a1 * d01 + b0 * x00 + b1 * x01)
            + l1 * (a0 * d10 + a1 * d11 + b0 * x10 + b1 * x11)
            for (f00, s00, d00, x00), (f01, s01, d01, x01), (f10, s10, d10, x10), (f11, s11, d11, x11)
            in zip(nodes[j], nodes[j + 1], nodes[j + row], nodes[j + row + 1], strict=True))

    @property
    def first_alpha_rad(self) -> float:
        """The first alpha node above zero (rad): where x_cp is taken at alpha = 0."""
        return (self.alpha0_deg + self.dalpha_deg) / _DEG


def _number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and isfinite(value)


def _positive_field(section, path: str, key: str, found: list[str], allow_zero: bool = False) -> None:
    if not isinstance(section, dict) or key not in section:
        found.append(f"{path}.{key}: missing")
        return
    value = section[key]
    if not (_number(value) and (value >= 0 if allow_zero else value > 0)):
        found.append(f"{path}.{key}: {_short(value)} must be a number {'>=' if allow_zero else '>'} 0")


def _short(value, limit: int = 80) -> str:
    """repr(value) cut to `limit` characters, so a huge value never floods a message."""
    text = repr(value) if not isinstance(value, (list, dict)) or len(value) < 20 else \
        f"<{type(value).__name__} of {len(value)} items>"
    return text if len(text) <= limit else text[:limit - 3] + "..."


def _axis_problem(values, key: str) -> str | None:
    """Why axes.<key> is not a uniform increasing list of finite numbers, or None."""
    where = f"axes.{key}"
    if not isinstance(values, list) or len(values) < 2:
        return f"{where}: must be a list of at least 2 numbers"
    for i, v in enumerate(values):
        if not _number(v):
            return f"{where}[{i}]: {_short(v)} must be a finite number"
    step = (values[-1] - values[0]) / (len(values) - 1)
    if step <= 0 or any(b <= a for a, b in zip(values, values[1:], strict=False)) or any(
            abs(v - (values[0] + i * step)) > 1e-6 * abs(step) + 1e-9 for i, v in enumerate(values)):
        return f"{where}: must be uniform and increasing"
    return None


_NUMBER_TYPES = {int, float}


def _good_row(row: list) -> bool:
    """Every entry a finite int or float (not bool) within COEFFICIENT_LIMIT: the checks of
    _grid_problem's loop over a row, made at once (a row that fails goes through the loop,
    which names the entry)."""
    return set(map(type, row)) <= _NUMBER_TYPES and all(map(isfinite, row)) and \
        max(map(abs, row)) <= COEFFICIENT_LIMIT


def _grid_problem(grid, key: str, shape: tuple[int, int] | None) -> str | None:
    where = f"coefficients.{key}"
    if not isinstance(grid, list):
        return f"{where}: missing or not a list of rows"
    if shape is None:
        return None
    if len(grid) != shape[0]:
        return f"{where}: has {len(grid)} rows, expected {shape[0]} (one per axes.log10_knudsen value)"
    for i, row in enumerate(grid):
        if not isinstance(row, list) or len(row) != shape[1]:
            n = len(row) if isinstance(row, list) else type(row).__name__
            return f"{where}[{i}]: has {n} entries, expected {shape[1]} (one per axes.alpha_total_deg value)"
        if _good_row(row):
            continue
        for j, v in enumerate(row):
            if not _number(v):
                return f"{where}[{i}][{j}]: {_short(v)} must be a finite number"
            if abs(v) > COEFFICIENT_LIMIT:
                return f"{where}[{i}][{j}]: {v!r} must be a number within +-{COEFFICIENT_LIMIT!r}"
    return None


def problems(data) -> list[str]:
    """Every way `data` (a parsed database) breaks the documented format; empty when valid.

    Each problem is "key.path: value reason" (docs/aero_database.md). The one
    check of the format: the FMU's loader and the database tools both call it.
    """
    if not isinstance(data, dict):
        return [f"top level: expected a JSON object, got {type(data).__name__}"]
    found: list[str] = []
    if data.get("format") != FORMAT_NAME:
        found.append(f"format: {_short(data.get('format'))} must be {FORMAT_NAME!r}")
    if data.get("version") != FORMAT_VERSION:
        found.append(f"version: {_short(data.get('version'))} must be {FORMAT_VERSION}")
    if not isinstance(data.get("name", ""), str):
        found.append(f"name: {_short(data.get('name'))} must be a string")
    _positive_field(data.get("geometry"), "geometry", "length_m", found)
    reference = data.get("reference")
    for key in ("area_m2", "length_m", "knudsen_length_m"):
        _positive_field(reference, "reference", key, found)
    # A moment point at the nose tip (station 0) is valid.
    _positive_field(reference, "reference", "moment_station_m", found, allow_zero=True)
    shape = _axes_shape(data.get("axes"), found)
    grids = _coefficient_grids(data.get("coefficients"), shape, found)
    found += _physical_problems(grids)
    assumptions = data.get("assumptions")
    if not (isinstance(assumptions, list) and all(isinstance(a, str) for a in assumptions)):
        found.append("assumptions: must be a list of strings")
    if len(found) > _MAX_PROBLEMS:
        found = found[:_MAX_PROBLEMS] + [f"... and {len(found) - _MAX_PROBLEMS} more problems"]
    return found


def _axes_shape(axes, found: list[str]) -> tuple[int, int] | None:
    """(rows, columns) = (Kn values, alpha values) of good axes, else None with problems noted."""
    if not isinstance(axes, dict):
        found.append("axes: missing or not an object")
        return None
    alpha, log_kn = axes.get("alpha_total_deg"), axes.get("log10_knudsen")
    alpha_problem = _axis_problem(alpha, "alpha_total_deg")
    kn_problem = _axis_problem(log_kn, "log10_knudsen")
    if isinstance(alpha, list) and alpha_problem is None and (
            abs(alpha[0]) > 1e-9 or abs(alpha[-1] - 180.0) > 1e-9):
        alpha_problem = f"axes.alpha_total_deg: runs {alpha[0]:g} to {alpha[-1]:g}, must run 0 to 180"
    found += [p for p in (alpha_problem, kn_problem) if p]
    if alpha_problem or kn_problem or not isinstance(alpha, list) or not isinstance(log_kn, list):
        return None
    return len(log_kn), len(alpha)


def _coefficient_grids(coefficients, shape, found: list[str]) -> dict:
    """The well-formed coefficient grids by name (all of them only when `shape` is known)."""
    if not isinstance(coefficients, dict):
        found.append("coefficients: missing or not an object")
        coefficients = {}
    found += [f"coefficients.{key}: unknown coefficient (expected {', '.join(COEFFICIENTS)})"
              for key in coefficients if key not in COEFFICIENTS]
    good = {}
    for key in COEFFICIENTS:
        if key not in coefficients:
            if key in REQUIRED_COEFFICIENTS:
                found.append(f"coefficients.{key}: missing")
            continue
        problem = _grid_problem(coefficients[key], key, shape)
        if problem:
            found.append(problem)
        elif shape is not None:
            good[key] = coefficients[key]
    return good


def _physical_problems(grids: dict) -> list[str]:
    """C_N vanishes at alpha_total 0 and 180 deg; roll damping C_lp is not positive."""
    found = []
    if "C_N" in grids:
        c_n = grids["C_N"]
        for column, label in ((0, "0"), (len(c_n[0]) - 1, "180")):
            row = max(range(len(c_n)), key=lambda i: abs(c_n[i][column]))
            if abs(c_n[row][column]) > ZERO_TOLERANCE:
                found.append(f"coefficients.C_N[{row}][{column}]: {c_n[row][column]!r} "
                             f"must be 0 at alpha_total {label} deg")
    if "C_lp" in grids:
        value, i, j = max((v, i, j) for i, row in enumerate(grids["C_lp"]) for j, v in enumerate(row))
        if value > ROLL_DAMPING_TOLERANCE:
            found.append(f"coefficients.C_lp[{i}][{j}]: {value!r} must be <= 0 (roll damping)")
    return found


def aero_table_from_dict(data: dict, source: str = "<database>") -> AeroTable:
    """Check a database dict with `problems` and build its AeroTable.

    Raises AeroDatabaseError listing every problem found, each prefixed by `source`.
    """
    found = problems(data)
    if found:
        raise AeroDatabaseError("; ".join(f"{source}: {problem}" for problem in found))
    reference, axes = data["reference"], data["axes"]
    alpha, log_kn = axes["alpha_total_deg"], axes["log10_knudsen"]
    zero = [[0.0] * len(alpha) for _ in log_kn]
    grids = tuple(tuple(tuple(float(v) for v in row) for row in data["coefficients"].get(name, zero))
                  for name in COEFFICIENTS)
    return AeroTable(
        name=str(data.get("name", source)), area=float(reference["area_m2"]),
        ref_length=float(reference["length_m"]), moment_station=float(reference["moment_station_m"]),
        knudsen_length=float(reference["knudsen_length_m"]),
        vehicle_length=float(data["geometry"]["length_m"]),
        alpha0_deg=float(alpha[0]), dalpha_deg=(alpha[-1] - alpha[0]) / (len(alpha) - 1),
        n_alpha=len(alpha), log_kn0=float(log_kn[0]),
        dlog_kn=(log_kn[-1] - log_kn[0]) / (len(log_kn) - 1), n_kn=len(log_kn), grids=grids,
    )


def load_aero_database(path) -> AeroTable:
    """Read and check a database JSON file (see docs/aero_database.md)."""
    path = Path(path)
    try:
        data = json.loads(read_table_bytes(path).decode("utf-8"))
    except FileNotFoundError:
        raise AeroDatabaseError(f"{path}: aero database file not found") from None
    except TableFileError as error:
        raise AeroDatabaseError(f"{path}: {error}") from None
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
