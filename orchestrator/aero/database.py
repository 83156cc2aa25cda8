"""Generate, write and check `trajmatch-aero` version 1 databases
(docs/aero_database.md).

The table is C(log10 Kn, alpha_total) = bridge(C_cont(alpha), C_fm(alpha), Kn)
for C_A, C_N, C_m (about the moment station), C_mq, C_lp and C_l0, with the
continuum (modified Newtonian) and free-molecular (Schaaf-Chambre) columns
computed once on the same panel mesh.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from rv6dof.aero_database import COEFFICIENTS, FORMAT_NAME, FORMAT_VERSION
from rv6dof.aero_database import problems as format_problems

from . import bridge as bridge_module
from .coefficients import (
    LOAD_SETS,
    RATE_STEP,
    Reference,
    case_panels,
    coefficient_table,
    regime_models,
    zero_alpha_derivatives,
)
from .errors import AeroInputError, read_input
from .geometry import AeroCase

FORMAT = FORMAT_NAME
VERSION = FORMAT_VERSION
DECIMALS = 7
"""Coefficients are written rounded to 1e-7 (absolute), far below the model error."""


def _rounded(a: np.ndarray) -> list:
    return (np.round(np.asarray(a, dtype=float), DECIMALS) + 0.0).tolist()


def _sig(x: float, digits: int = 6) -> float:
    return float(f"{x:.{digits}g}")


def _assumptions(case: AeroCase, cp_max: float) -> list[str]:
    g, f, m = case.geometry, case.flow, case.mesh
    friction = (f"Continuum skin friction: constant C_f = {f.skin_friction_coefficient:g} on "
                "windward panels along the local tangential flow."
                if f.skin_friction_coefficient > 0 else
                "No skin friction in the continuum limit (pressure only), so continuum "
                "C_lp = 0; a laminar C_f of about 0.004 would add about 0.03 to C_A.")
    return [
        f"Knudsen number Kn = lambda / {case.knudsen_length_m:g} m "
        "(reference.knudsen_length_m), lambda the free-stream mean free path.",
        f"Bridge: {bridge_module.BRIDGE_DESCRIPTION}; applied to C_A, C_N, C_m (about the "
        "moment station), C_mq, C_lp and C_l0; x_cp is not bridged.",
        f"Continuum limit: modified Newtonian, Cp = Cp_max sin^2(delta) on windward panels, "
        f"0 in shadow and on a leeward base; Cp_max = {cp_max:.5f} from the Rayleigh pitot "
        f"formula as M -> infinity, gamma = {f.gamma:g} (Bertin 1994).",
        friction,
        "Free-molecular limit: Schaaf and Chambre (1958) panel pressure and shear with "
        f"accommodation sigma_n = {f.accommodation_normal:g}, sigma_t = "
        f"{f.accommodation_tangential:g}, base included.",
        f"Wall temperature T_w = {f.wall_temperature_K:g} K, uniform and constant.",
        f"Speed ratio s = V / sqrt(2 R T_inf) = {f.speed_ratio:.4f} from V = "
        f"{f.design_speed_m_s:g} m/s, T_inf = {f.freestream_temperature_K:g} K, R = "
        f"{f.gas_constant_J_kgK:g} J/(kg K), one value for the whole table "
        f"(T_w/T_inf = {f.temperature_ratio:.4f}).",
        "No Mach, Reynolds-number or real-gas dependence beyond the above; the "
        "coefficients depend on Kn and alpha_total only.",
        f"Reference area pi R_b^2 = {g.reference_area_m2:.6f} m^2, reference length "
        f"d = 2 R_b = {g.reference_length_m:g} m, rates non-dimensionalised as omega d / (2V).",
        f"Moments C_m, C_mq, C_lp about {case.moment_station_m:g} m behind the nose; "
        "C_m = x_cp C_N / d with x_cp from that point, positive toward the nose.",
        "Damping derivatives: quasi-steady, from the local incidence of the rotating body "
        "(panel velocity V + omega x r about the moment station) in both regimes, by "
        f"central differences of step {RATE_STEP:g} in the rate; no alpha-dot terms. C_mq "
        "is for pitching in the plane of the axis and the velocity.",
        "C_l0 = 0: the vehicle is axisymmetric (no roll torque).",
        f"Sphere-cone r_n = {g.nose_radius_m:g} m, R_b = {g.base_radius_m:g} m, L = "
        f"{g.length_m:g} m, cone half-angle {math.degrees(g.cone_half_angle_rad):.4f} deg "
        "from L = R_b/tan(th_c) - r_n (1/sin(th_c) - 1); flat base.",
        f"Surface mesh: {m.cap_rings} cap, {m.cone_rings} cone and {m.base_rings} base rings "
        f"x {m.azimuth_panels} azimuthal panels, midpoint rule with exact panel areas.",
    ]


def generate_database(case: AeroCase, on_progress=None) -> dict[str, Any]:
    """The database of a case (from `geometry.load_geometry`) as a JSON-ready dict.
    on_progress(done, total, what): told as each of the 2 x len(LOAD_SETS) load tables (each
    regime's, every panel at every alpha: nearly all the time) is done."""
    g = case.geometry
    ref = Reference.from_case(case)
    panels = case_panels(case)
    continuum, free_molecular = regime_models(case)
    alpha = case.table.alpha_deg()
    log_kn = case.table.log10_knudsen()
    total = 2 * len(LOAD_SETS)
    done = iter(range(1, total + 1))

    def told(regime: str):
        return None if on_progress is None else lambda name: on_progress(next(done), total, f"{regime}, {name}")

    cont = coefficient_table(continuum, panels, ref, alpha, on_loads=told("continuum"))
    fm = coefficient_table(free_molecular, panels, ref, alpha, on_loads=told("free-molecular"))
    cont["C_l0"] = np.zeros_like(alpha)  # axisymmetric: exactly zero
    fm["C_l0"] = np.zeros_like(alpha)
    weight = bridge_module.bridge_factor(log_kn)[:, None]
    limits = {
        name: {k: _sig(v) for k, v in asdict(zero_alpha_derivatives(model, panels, ref)).items()}
        for name, model in (("continuum", continuum), ("free_molecular", free_molecular))
    }
    return {
        "format": FORMAT,
        "version": VERSION,
        "name": case.name,
        "description": case.description,
        "geometry": {"nose_radius_m": g.nose_radius_m, "base_radius_m": g.base_radius_m,
                     "length_m": g.length_m},
        "reference": {"area_m2": g.reference_area_m2, "length_m": g.reference_length_m,
                      "moment_station_m": case.moment_station_m,
                      "knudsen_length_m": case.knudsen_length_m},
        "axes": {"alpha_total_deg": alpha.tolist(), "log10_knudsen": log_kn.tolist()},
        "coefficients": {
            name: _rounded(cont[name][None, :] + (fm[name] - cont[name])[None, :] * weight)
            for name in COEFFICIENTS
        },
        "assumptions": _assumptions(case, continuum.cp_max),
        "bridge": bridge_module.BRIDGE_DESCRIPTION,
        "generator": {
            "tool": "orchestrator.aero (trajmatch aero generate)",
            "cone_half_angle_deg": _sig(math.degrees(g.cone_half_angle_rad), 8),
            "speed_ratio": _sig(case.flow.speed_ratio),
            "cp_max": _sig(continuum.cp_max),
            "panels": len(panels),
            "limits_at_zero_alpha": limits,
        },
    }


def _block(value: Any, indent: str) -> str:
    return json.dumps(value, indent=2).replace("\n", "\n" + indent)


def dumps_database(db: dict[str, Any]) -> str:
    """JSON text: metadata indented, one line per axis and per coefficient row."""
    parts = []
    for key, value in db.items():
        if key == "axes":
            body = ",\n".join(f"    {json.dumps(k)}: {json.dumps(v)}" for k, v in value.items())
            text = "{\n" + body + "\n  }"
        elif key == "coefficients":
            body = ",\n".join(
                f"    {json.dumps(k)}: [\n" + ",\n".join(f"      {json.dumps(row)}" for row in rows)
                + "\n    ]" for k, rows in value.items())
            text = "{\n" + body + "\n  }"
        else:
            text = _block(value, "  ")
        parts.append(f"  {json.dumps(key)}: {text}")
    return "{\n" + ",\n".join(parts) + "\n}\n"


def write_database(db: dict[str, Any], path: str | Path) -> Path:
    """Write the database as JSON (UTF-8), creating the parent directory; the file appears
    whole or not at all."""
    from ..io.atomic import write_atomic

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_atomic(path, dumps_database(db).encode("utf-8"))
    return path


# --- reading and checking ---------------------------------------------------

@dataclass(frozen=True)
class AeroDatabase:
    """A checked database: axes (deg, log10 Kn), coefficient arrays [Kn, alpha]."""

    name: str
    length_m: float
    reference_length_m: float
    moment_station_m: float
    knudsen_length_m: float
    alpha_deg: np.ndarray
    log10_knudsen: np.ndarray
    coefficients: dict[str, np.ndarray]


def check_database(data: Any, source: str | Path = "<database>") -> AeroDatabase:
    """Check a parsed database with the core's one format check (`rv6dof.aero_database.problems`,
    docs/aero_database.md); one AeroInputError lists all problems."""
    problems = format_problems(data)
    if problems:
        raise AeroInputError(source, problems)
    axes, reference = data["axes"], data["reference"]
    alpha = np.asarray(axes["alpha_total_deg"], dtype=float)
    log_kn = np.asarray(axes["log10_knudsen"], dtype=float)
    tables = {name: np.asarray(data["coefficients"][name], dtype=float)
              for name in COEFFICIENTS if name in data["coefficients"]}
    tables.setdefault("C_l0", np.zeros((len(log_kn), len(alpha))))
    return AeroDatabase(name=data.get("name", ""), length_m=float(data["geometry"]["length_m"]),
                        reference_length_m=float(reference["length_m"]),
                        moment_station_m=float(reference["moment_station_m"]),
                        knudsen_length_m=float(reference["knudsen_length_m"]),
                        alpha_deg=alpha, log10_knudsen=log_kn, coefficients=tables)


def load_database_checked(path: str | Path) -> AeroDatabase:
    """Read and check a database file; AeroInputError names the file and each bad field."""
    text = read_input(path)
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise AeroInputError(path, [f"line {exc.lineno}: invalid JSON: {exc.msg}"]) from exc
    return check_database(data, path)
