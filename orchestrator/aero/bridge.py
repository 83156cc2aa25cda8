"""Bridging between continuum and free-molecular coefficients in Knudsen number.

Sine-squared bridge of Wilmoth, Mitcheltree and Moss, J. Spacecraft and
Rockets 36(3), 1999, constants as commonly quoted (models/aero/README.md,
"Assumptions of the example database"):

    f(Kn) = sin^2( pi (3/8 + (1/8) log10 Kn) ),  1e-3 <= Kn <= 10,
    f = 0 below, 1 above;  C = C_cont + (C_fm - C_cont) f(Kn).

This is the one place the bridge is defined: replace `bridge_factor` (and
`BRIDGE_DESCRIPTION`, written into the database) to change it.
"""

from __future__ import annotations

import numpy as np

KN_CONTINUUM = 1e-3
"""Knudsen number at and below which the continuum coefficients apply."""
KN_FREE_MOLECULAR = 10.0
"""Knudsen number at and above which the free-molecular coefficients apply."""

BRIDGE_DESCRIPTION = (
    "sine-squared bridge (Wilmoth, Mitcheltree and Moss 1999): "
    "C = C_cont + (C_fm - C_cont) sin^2(pi (3/8 + log10(Kn)/8)) for "
    "1e-3 <= Kn <= 10, C_cont below, C_fm above"
)


def bridge_factor(log10_kn: np.ndarray | float) -> np.ndarray:
    """Free-molecular weight f in [0, 1] at log10 Kn (dimensionless), monotone."""
    lg = np.clip(np.asarray(log10_kn, dtype=float),
                 np.log10(KN_CONTINUUM), np.log10(KN_FREE_MOLECULAR))
    return np.sin(np.pi * (3.0 / 8.0 + lg / 8.0)) ** 2


def bridge(c_cont: np.ndarray, c_fm: np.ndarray, log10_kn: np.ndarray | float) -> np.ndarray:
    """Bridged coefficient; broadcasts log10_kn (..., 1) against coefficient rows."""
    f = bridge_factor(log10_kn)
    return c_cont + (c_fm - c_cont) * f
