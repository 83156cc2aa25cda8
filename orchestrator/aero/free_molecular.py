"""Free-molecular limit: diffuse/specular reflection from a Maxwellian stream
(Schaaf and Chambre, Flow of Rarefied Gases, Princeton 1958).

Per panel at angle th to the flow, speed ratio s = V / sqrt(2 R T_inf),
x = s sin(th) (negative on lee panels, which still take load), T_w / T_inf:

    Cp   = (1/s^2) { [ (2 - sn) x/sqrt(pi) + (sn/2) sqrt(Tw/T) ] exp(-x^2)
                   + [ (2 - sn)(x^2 + 1/2) + (sn/2) sqrt(pi) sqrt(Tw/T) x ] (1 + erf x) }
    Ctau = st cos(th) / (s sqrt(pi)) [ exp(-x^2) + sqrt(pi) x (1 + erf x) ]

Same stress-model interface as newtonian.ModifiedNewtonian; with a local
velocity v (units of V_inf) the local speed ratio is s |v| and q_local =
q_inf |v|^2, so in q_inf units Cp uses x = s (v . n) and the 1/s^2 of the
free stream, and the shear vector is -st/(s sqrt(pi)) [ ... ] v_t.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.special import erfc

from .newtonian import shear_direction


@dataclass(frozen=True)
class DiffuseReflection:
    """Schaaf-Chambre panel pressure and shear.

    speed_ratio: s of the free stream; temperature_ratio: T_w / T_inf;
    sigma_n, sigma_t: normal and tangential accommodation (1: fully diffuse).
    """

    speed_ratio: float
    temperature_ratio: float
    sigma_n: float = 1.0
    sigma_t: float = 1.0

    def __call__(self, v: np.ndarray, normals: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        s, sn = self.speed_ratio, self.sigma_n
        vn, vt = shear_direction(v, normals)
        x = s * vn
        e = np.exp(-x * x)
        one_erf = erfc(-x)  # 1 + erf(x), accurate for x << 0
        root_t = math.sqrt(self.temperature_ratio)
        cp = (((2.0 - sn) * x / math.sqrt(math.pi) + 0.5 * sn * root_t) * e
              + ((2.0 - sn) * (x * x + 0.5) + 0.5 * sn * math.sqrt(math.pi) * root_t * x)
              * one_erf) / (s * s)
        shear = self.sigma_t / (s * math.sqrt(math.pi)) * (e + math.sqrt(math.pi) * x * one_erf)
        return cp, -shear[..., None] * vt
