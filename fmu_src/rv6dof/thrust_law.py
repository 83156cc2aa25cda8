"""The thrust law of the thrust augmentation: drag compensation (method Eqs. 14-16).

The candidate (1) gets the thrust T that makes its axial specific force the
reference's (2) (docs/method.md, "Thrust augmentation"):

    (F_Ax1 + T) / m1 = a_ref,   a_ref = F_Ax2 / m2,
    T = clamp(m1 a_ref - F_Ax1, 0, thrust_max),

with F_Ax1 the candidate's AERODYNAMIC axial force alone (the vehicle FMU's
output F_Ax_aero; its F_Ax includes the thrust, which would make the law an
algebraic loop) and m1 its current mass (output `mass`). The clamp: a motor
cannot pull (T >= 0) and has a largest thrust. Mode "off" gives T = 0.

The variable table of build/ThrustLaw.fmu is here too (one source for the
slave fmu_src/ThrustLaw.py and the build's units).
"""

from math import isfinite

from .interface import DEFAULTS, Variable, limit_problem

MODES = ("drag_compensation", "off")

VEHICLE_MASS = float(DEFAULTS["m"]) + float(DEFAULTS["propellant_mass"])
"""The vehicle FMU's output mass at its defaults (kg): the start of the law's input mass, so a
host that runs the law on its defaults steps it (a mass <= 0 stops the law)."""

VARIABLES = (
    Variable("a_ref", "Real", "input", 0.0, "m/s2",
             "reference axial specific force F_Ax2 / m2 (n1 component, gravity excluded)"),
    Variable("F_Ax_aero", "Real", "input", 0.0, "N",
             "candidate's aerodynamic axial force alone, n1 component (vehicle output F_Ax_aero)"),
    Variable("mass", "Real", "input", VEHICLE_MASS, "kg", "candidate's current mass (vehicle output mass)"),
    Variable("thrust_max", "Real", "parameter", 1.0e4, "N", "largest thrust the motor gives", 0.0, 1.0e9),
    Variable("thrust", "Real", "output", 0.0, "N",
             "thrust command clamp(mass a_ref - F_Ax_aero, 0, thrust_max) (0 in mode off)",
             depends_on=("a_ref", "F_Ax_aero", "mass")),
    Variable("mode", "String", "parameter", "drag_compensation", "",
             "thrust law: drag_compensation (match the reference's axial specific force) or off (no thrust)"),
)
UNITS = {variable.name: variable.unit for variable in VARIABLES if variable.kind == "Real"}
_THRUST_MAX = VARIABLES[3]


def thrust_command(mode: str, thrust_max: float, a_ref: float, f_ax_aero: float, mass: float) -> float:
    """T (N) = clamp(mass a_ref - F_Ax_aero, 0, thrust_max) in drag_compensation, 0 when off."""
    if mode == "off":
        return 0.0
    demand = mass * a_ref - f_ax_aero
    if demand <= 0.0:
        return 0.0
    return thrust_max if demand > thrust_max else demand


def parameter_problems(mode: str, thrust_max: float) -> list[str]:
    """Every invalid parameter of the law, naming it and its value."""
    found = []
    if mode not in MODES:
        found.append(f"mode = {mode!r} must be one of {', '.join(MODES)}")
    problem = limit_problem(_THRUST_MAX, thrust_max)
    if problem:
        found.append(problem)
    return [f"parameter {problem}" for problem in found]


def input_problems(a_ref: float, f_ax_aero: float, mass: float) -> list[str]:
    """Every input that makes no thrust command: non-finite values, mass <= 0."""
    found = [f"input {name} = {value!r} is not finite"
             for name, value in (("a_ref", a_ref), ("F_Ax_aero", f_ax_aero), ("mass", mass))
             if not isfinite(value)]
    if isfinite(mass) and mass <= 0.0:
        found.append(f"input mass = {mass!r} must be > 0 kg (connect the vehicle's output mass)")
    return found
