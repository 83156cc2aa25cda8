"""Database coefficients along an altitude range, prepared for plotting.

Kn = lambda(h) / knudsen_length with lambda from the US Standard Atmosphere
1976 table (rv6dof.atmosphere). The database is interpolated linearly in
log10 Kn (edge rows beyond the axis, as the FMU does); slopes at alpha = 0
are taken from the first alpha node above 0, as the FMU sees them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from .database import AeroDatabase

FT_TO_M = 0.3048
EXAMPLE_WINDOW_FT = (245_000.0, 400_000.0)
"""Altitude window of the example trajectory (ft): 74.7 to 121.9 km."""


class Atmosphere(Protocol):
    def at(self, altitude_m: float) -> tuple[float, float, float, float]:
        """(density kg/m^3, temperature K, speed of sound m/s, mean free path m)."""


@dataclass(frozen=True)
class AltitudeProfile:
    """Coefficients at alpha -> 0 against altitude (arrays of equal length).

    C_Na per rad; x_cp in m behind the nose; C_mq, C_lp about the database's
    moment station (m behind the nose).
    """

    name: str
    altitude_m: np.ndarray
    knudsen: np.ndarray
    C_A0: np.ndarray
    C_Na: np.ndarray
    x_cp_from_nose_m: np.ndarray
    C_mq: np.ndarray
    C_lp: np.ndarray
    moment_station_m: float
    knudsen_length_m: float
    length_m: float


def _rows_at(db: AeroDatabase, name: str, log10_kn: np.ndarray, column: int) -> np.ndarray:
    """One alpha column of a coefficient, linear in log10 Kn, clamped at the axis ends."""
    return np.interp(log10_kn, db.log10_knudsen, db.coefficients[name][:, column])


def altitude_profile(db: AeroDatabase, atmosphere: Atmosphere,
                     altitudes_m: np.ndarray | None = None) -> AltitudeProfile:
    """Profile over altitudes_m (default: the example window, 1,000 ft steps)."""
    if altitudes_m is None:
        lo, hi = EXAMPLE_WINDOW_FT
        altitudes_m = np.arange(lo, hi + 1.0, 1000.0) * FT_TO_M
    h = np.asarray(altitudes_m, dtype=float)
    mfp = np.array([atmosphere.at(float(x))[3] for x in h])
    kn = mfp / db.knudsen_length_m
    lg = np.log10(kn)
    a1 = math.radians(db.alpha_deg[1])
    c_na = _rows_at(db, "C_N", lg, 1) / a1
    c_ma = _rows_at(db, "C_m", lg, 1) / a1
    return AltitudeProfile(
        name=db.name, altitude_m=h, knudsen=kn,
        C_A0=_rows_at(db, "C_A", lg, 0), C_Na=c_na,
        x_cp_from_nose_m=db.moment_station_m - c_ma * db.reference_length_m / c_na,
        C_mq=_rows_at(db, "C_mq", lg, 0), C_lp=_rows_at(db, "C_lp", lg, 0),
        moment_station_m=db.moment_station_m, knudsen_length_m=db.knudsen_length_m,
        length_m=db.length_m,
    )
