"""Units of what the reports show: design parameters, channels, and the tracking error J.

J = sum_i W_i integral (x_i - x~_i)^2 dt (orchestrator.matching.metrics; trapezoid over
the grid, so each channel's part carries its unit squared times seconds). The weights W_i
are pure numbers applied to SI values, so J's unit is that of its weighted channels:
(m/s)^2 s = m^2/s for u, v, w; (rad/s)^2 s = rad^2/s for p_bar, q, r; m^2 s for X, Y, Z;
rad^2 s for psi, theta. With the method's W (velocities and rates at 1) J reads
"m^2/s (u, v, w) + rad^2/s (p_bar, q, r)"; its number is dominated by v and w.
"""

from rv6dof.frames import STATE_NAMES
from rv6dof.interface import UNITS as FMU_UNITS

UNITS = {**FMU_UNITS, "m": "kg", "x_cm": "m", "Ixx": "kg m^2", "I": "kg m^2", "propellant_mass": "kg",
         "propellant_station": "m", "X": "m", "Y": "m", "Z": "m",
         "psi": "rad", "theta": "rad", "u": "m/s", "v": "m/s", "w": "m/s", "p_bar": "rad/s", "q": "rad/s",
         "r": "rad/s", "altitude": "m", "speed": "m/s"}
"""Units as the reports write them: these spelled out, every other FMU variable (any parameter
a scenario may free: q0, C_A_scale, body_gm, ...) with its modelDescription unit."""

J_PART_UNITS = {"m": "m^2 s", "rad": "rad^2 s", "m/s": "m^2/s", "rad/s": "rad^2/s"}
"""A channel's unit -> the unit of its part of J (unit^2 x s)."""


def label(name: str, unit: str | None = None) -> str:
    """'name (unit)' with the name's unit from UNITS (or the one given); the bare name if none."""
    unit = unit or UNITS.get(name)
    return f"{name} ({unit})" if unit else name


def j_unit(weights, short: bool = False) -> str:
    """J's unit for these weights (STATE_NAMES order): the units of its parts, each naming
    its channels, e.g. 'm^2/s (u, v, w) + rad^2/s (p_bar, q, r)' ('m^2/s + rad^2/s' short)."""
    parts: dict[str, list[str]] = {}
    for name, weight in zip(STATE_NAMES, weights, strict=True):
        if weight > 0:
            parts.setdefault(J_PART_UNITS[UNITS[name]], []).append(name)
    if len(parts) == 1 or short:
        return " + ".join(parts)
    return " + ".join(f"{unit} ({', '.join(names)})" for unit, names in parts.items())
