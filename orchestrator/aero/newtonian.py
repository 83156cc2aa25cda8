"""Continuum limit: modified Newtonian pressure (Bertin, Hypersonic
Aerothermodynamics, AIAA 1994, ch. 6), optional constant skin friction.

A stress model maps the local velocity v of each panel through the air
(body frame, in units of V_inf, so a rotating body sees v = e_V + omega x r / V)
to the pressure coefficient and shear-stress vector, both per free-stream
dynamic pressure q_inf (so they include the local dynamic pressure |v|^2).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


def cp_max_rayleigh(gamma: float, mach: float = math.inf) -> float:
    """Stagnation pressure coefficient behind a normal shock (Rayleigh pitot formula).

    Cp_max = (p_02/p_inf - 1) / (gamma M^2 / 2); as M -> inf
    Cp_max -> [(g+1)^2/(4g)]^(g/(g-1)) * 4/(g+1)  (1.8394 for g = 1.4).
    """
    g = gamma
    if math.isinf(mach):
        return ((g + 1.0) ** 2 / (4.0 * g)) ** (g / (g - 1.0)) * 4.0 / (g + 1.0)
    m2 = mach * mach
    p02_p1 = (((g + 1.0) ** 2 * m2) / (4.0 * g * m2 - 2.0 * (g - 1.0))) ** (g / (g - 1.0)) \
        * (1.0 - g + 2.0 * g * m2) / (g + 1.0)
    return (p02_p1 - 1.0) / (0.5 * g * m2)


def shear_direction(v: np.ndarray, normals: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Normal velocity component v.n (...,n) and tangential part v_t (...,n,3)."""
    vn = np.einsum("...k,...k->...", v, normals)
    return vn, v - vn[..., None] * normals


@dataclass(frozen=True)
class ModifiedNewtonian:
    """Cp = Cp_max sin^2(delta) on windward panels, 0 in shadow.

    skin_friction: constant C_f on windward panels, along the local
    tangential air velocity (0: pressure only, as in the reference values).
    """

    cp_max: float
    skin_friction: float = 0.0

    def __call__(self, v: np.ndarray, normals: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        vn, vt = shear_direction(v, normals)
        windward = np.maximum(vn, 0.0)
        cp = self.cp_max * windward ** 2
        if self.skin_friction == 0.0:
            return cp, np.zeros_like(vt)
        speed = np.linalg.norm(v, axis=-1)
        vt_mag = np.linalg.norm(vt, axis=-1)
        scale = np.where((vn > 0.0) & (vt_mag > 1e-12),
                         self.skin_friction * speed ** 2 / np.maximum(vt_mag, 1e-12), 0.0)
        return cp, -scale[..., None] * vt
