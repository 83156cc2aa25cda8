"""Force, moment and damping coefficients by integrating panel stresses.

Body frame as in panels.py (x toward the nose). The vehicle moves through
still air with velocity V (cos a, 0, sin a) at total angle of attack a in
the x-z plane and rotates with omega about the moment station o; a panel at
r (from o) moves with V e_V + omega x r, and its local incidence and dynamic
pressure follow from that (quasi-steady, no alpha-dot terms). With the
non-dimensional rates (p, q, r) d / (2V):

    C_A = -F_x / (q_inf A),  C_N = -F_z / (q_inf A)   (docs/aero_database.md)
    C_m =  M_y / (q_inf A d) = x_cp C_N / d,  C_l = M_x / (q_inf A d)
    C_mq = dC_m / d(q d/2V),  C_lp = dC_l / d(p d/2V)  (central differences)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from .free_molecular import DiffuseReflection
from .geometry import AeroCase
from .newtonian import ModifiedNewtonian, cp_max_rayleigh
from .panels import Panels, sphere_cone_panels

StressModel = Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]

RATE_STEP = 1e-4
"""Step in the non-dimensional rate for the damping derivatives; the stresses
are smooth (C1 at the shadow line) in the rate, so the central-difference
error is O(1e-8) relative, far below the mesh error."""

_CHUNK_VALUES = 3_000_000  # float64 values per alpha block (about 24 MB)


@dataclass(frozen=True)
class Reference:
    """Reference area A (m^2), length d (m), moment station (m behind the nose)."""

    area_m2: float
    length_m: float
    station_m: float

    @classmethod
    def from_case(cls, case: AeroCase) -> "Reference":
        g = case.geometry
        return cls(g.reference_area_m2, g.reference_length_m, case.moment_station_m)


def regime_models(case: AeroCase) -> tuple[ModifiedNewtonian, DiffuseReflection]:
    """(continuum, free-molecular) stress models of a case's flow settings."""
    f = case.flow
    continuum = ModifiedNewtonian(cp_max_rayleigh(f.gamma), f.skin_friction_coefficient)
    free_molecular = DiffuseReflection(f.speed_ratio, f.temperature_ratio,
                                       f.accommodation_normal, f.accommodation_tangential)
    return continuum, free_molecular


def case_panels(case: AeroCase) -> Panels:
    return sphere_cone_panels(case.geometry, case.mesh)


def body_loads(model: StressModel, panels: Panels, ref: Reference, alpha_rad: np.ndarray,
               omega_hat: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> dict[str, np.ndarray]:
    """C_A, C_N, C_m, C_l at each total angle of attack (rad), body rates omega d/(2V)."""
    alpha = np.atleast_1d(np.asarray(alpha_rad, dtype=float))
    r = panels.points_m + np.array([ref.station_m, 0.0, 0.0])
    rate_v = np.cross(np.asarray(omega_hat, dtype=float) * (2.0 / ref.length_m), r)
    weights = panels.areas_m2 / ref.area_m2
    out = np.empty((len(alpha), 2, 3))
    block = max(1, _CHUNK_VALUES // (3 * len(panels)))
    for start in range(0, len(alpha), block):
        a = alpha[start:start + block]
        e_v = np.stack([np.cos(a), np.zeros_like(a), np.sin(a)], -1)
        v = e_v[:, None, :] + rate_v[None, :, :]
        cp, tau = model(v, panels.normals)
        f = (tau - cp[..., None] * panels.normals) * weights[:, None]
        out[start:start + block, 0] = f.sum(axis=1)
        out[start:start + block, 1] = np.cross(r, f).sum(axis=1) / ref.length_m
    return {"C_A": -out[:, 0, 0], "C_N": -out[:, 0, 2],
            "C_m": out[:, 1, 1], "C_l": out[:, 1, 0]}


LOAD_SETS = ("static", "pitch rate +", "pitch rate -", "roll rate +", "roll rate -")
"""The body_loads sets coefficient_table computes, in its order (on_loads names each)."""


def coefficient_table(model: StressModel, panels: Panels, ref: Reference,
                      alpha_deg: np.ndarray, rate_step: float = RATE_STEP,
                      on_loads=None) -> dict[str, np.ndarray]:
    """C_A, C_N, C_m, C_mq, C_lp, C_l0 over alpha_total (deg) for one regime. on_loads(name):
    told as each of the LOAD_SETS is done (the long part: every panel at every alpha)."""
    alpha = np.radians(alpha_deg)
    rates = {"static": (0.0, 0.0, 0.0), "pitch rate +": (0.0, rate_step, 0.0),
             "pitch rate -": (0.0, -rate_step, 0.0), "roll rate +": (rate_step, 0.0, 0.0),
             "roll rate -": (-rate_step, 0.0, 0.0)}
    loads = {}
    for name in LOAD_SETS:
        loads[name] = body_loads(model, panels, ref, alpha, rates[name])
        if on_loads:
            on_loads(name)
    static, q_up, q_dn = loads["static"], loads["pitch rate +"], loads["pitch rate -"]
    p_up, p_dn = loads["roll rate +"], loads["roll rate -"]
    return {
        "C_A": static["C_A"], "C_N": static["C_N"], "C_m": static["C_m"],
        "C_mq": (q_up["C_m"] - q_dn["C_m"]) / (2.0 * rate_step),
        "C_lp": (p_up["C_l"] - p_dn["C_l"]) / (2.0 * rate_step),
        "C_l0": static["C_l"],
    }


@dataclass(frozen=True)
class ZeroAlphaDerivatives:
    """Small-angle aerodynamics: C_A0; C_Na, C_ma per rad; x_cp (m behind the nose);
    C_mq, C_lp at alpha = 0 about the reference station."""

    C_A0: float
    C_Na: float
    C_ma: float
    x_cp_from_nose_m: float
    C_mq: float
    C_lp: float


def zero_alpha_derivatives(model: StressModel, panels: Panels, ref: Reference,
                           alpha_step_rad: float = 1e-4) -> ZeroAlphaDerivatives:
    """Derivatives at alpha = 0 by central differences in alpha (rad)."""
    h = alpha_step_rad
    loads = body_loads(model, panels, ref, np.array([-h, 0.0, h]))
    c_na = (loads["C_N"][2] - loads["C_N"][0]) / (2.0 * h)
    c_ma = (loads["C_m"][2] - loads["C_m"][0]) / (2.0 * h)
    table = coefficient_table(model, panels, ref, np.array([0.0]))
    return ZeroAlphaDerivatives(
        C_A0=float(loads["C_A"][1]), C_Na=float(c_na), C_ma=float(c_ma),
        x_cp_from_nose_m=float(ref.station_m - c_ma * ref.length_m / c_na),
        C_mq=float(table["C_mq"][0]), C_lp=float(table["C_lp"][0]),
    )
