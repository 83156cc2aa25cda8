"""The FMU interface of the vehicle model: every variable, its unit, default and limits.

One table for both FMUs: the pythonfmu slave registers these variables in
this order (so value references are their positions in VARIABLES), and the
native build generates its modelDescription.xml and C tables from it.

Defaults: the full-weight vehicle of the worked example (docs/method.md,
Table 1) at the example start state (400,000 ft, 7,000 m/s, flight-path angle
-25 deg, 3 deg angle of attack, spin 1 rev/s).

Limits are the range a value must lie in to mean anything physical (inclusive,
None = unbounded); outside it the parameter is refused before any step, so no
finite input can overflow inside the integrator (docs/equations.md, "Domain").
"""

import math
from dataclasses import dataclass

from .bodies import WGS84
from .earth import EARTH_MODELS
from .frames import STATE_NAMES, STATE_UNITS
from .gravity import STANDARD_GRAVITY
from .observations import OBSERVATION_NAMES, OBSERVATION_UNITS


@dataclass(frozen=True, slots=True)
class Variable:
    """One FMU variable. kind: Real, Boolean or String; causality: parameter, input or output.

    depends_on (outputs): the inputs the output follows within a communication point (direct
    feedthrough, the FMUs' ModelStructure dependencies); empty: a function of the state alone.
    """

    name: str
    kind: str
    causality: str
    default: float | bool | str
    unit: str
    description: str
    lower: float | None = None
    upper: float | None = None
    depends_on: tuple[str, ...] = ()


_V0, _GAMMA0, _ALPHA0 = 7000.0, math.radians(-25.0), math.radians(3.0)
SPEED_LIMIT = 1.0e5
"""Largest |u|, |v|, |w| accepted (m/s): over ten times Earth escape speed."""
RATE_LIMIT = 1.0e4
"""Largest |p_bar|, |q|, |r| accepted (rad/s)."""
SCALE_LIMIT = 1.0e3
"""Largest factor accepted on density and on the aerodynamic coefficients."""
C_N_SCALE_MIN = 1.0e-6
"""Smallest C_N_scale: at 0 there is no normal force and x_cp (C_m d / C_N) and the
static margin have no finite value."""


def _real(name, default, unit, description, lower=None, upper=None):
    return Variable(name, "Real", "parameter", float(default), unit, description, lower, upper)


FEEDTHROUGH = ("F_Ax", "thrust_applied", "axial_specific_force")
"""The outputs that follow the input `thrust` at once: rv6dof.observations.propulsion_outputs adds
the thrust applied now (the input while propellant is left). Every other output is a function of
the state; the thrust acts on it only through the next step."""


def _output(name, unit, description):
    return Variable(name, "Real", "output", 0.0, unit, description,
                    depends_on=("thrust",) if name in FEEDTHROUGH else ())


REAL_PARAMETERS = (
    _real("m", 149.96, "kg", "dry (inert) vehicle mass, without propellant", 1.0e-6, 1.0e9),
    _real("x_cm", 0.0, "m", "dry vehicle's centre of mass from point o along the axis, positive toward the nose",
          -1.0e3, 1.0e3),
    _real("Ixx", 2.56, "kg.m2", "dry vehicle's axial moment of inertia", 1.0e-12, 1.0e12),
    _real("I", 22.477, "kg.m2", "dry vehicle's transverse moment of inertia about point o", 1.0e-12, 1.0e12),
    _real("reference_station", 0.91, "m", "distance of point o behind the nose", 0.0, 1.0e3),
    _real("X0", 0.0, "m", "initial X of point o, inertial frame (i1 horizontal)", -1.0e8, 1.0e8),
    _real("Y0", 0.0, "m", "initial Y of point o, inertial frame (i2 horizontal)", -1.0e8, 1.0e8),
    _real("h0", 121920.0, "m", "initial altitude of point o (h = -Z; geodetic on a round Earth)",
          0.0, 1.0e8),
    _real("psi0", 0.0, "rad", "initial yaw angle of the nonrolling frame", -100.0, 100.0),
    _real("theta0", _GAMMA0 + _ALPHA0, "rad", "initial pitch angle of the nonrolling frame",
          -math.pi / 2, math.pi / 2),
    _real("u0", _V0 * math.cos(_ALPHA0), "m/s", "initial axial velocity of o, N frame",
          -SPEED_LIMIT, SPEED_LIMIT),
    _real("v0", 0.0, "m/s", "initial lateral velocity of o, N frame", -SPEED_LIMIT, SPEED_LIMIT),
    _real("w0", _V0 * math.sin(_ALPHA0), "m/s", "initial normal velocity of o, N frame",
          -SPEED_LIMIT, SPEED_LIMIT),
    _real("p_bar0", 2.0 * math.pi, "rad/s", "initial body roll rate", -RATE_LIMIT, RATE_LIMIT),
    _real("q0", 0.0, "rad/s", "initial pitch rate of the N frame", -RATE_LIMIT, RATE_LIMIT),
    _real("r0", 0.0, "rad/s", "initial yaw rate of the N frame", -RATE_LIMIT, RATE_LIMIT),
    _real("g0", STANDARD_GRAVITY, "m/s2", "gravity at sea level", 0.0, 1.0e3),
    _real("density_scale", 1.0, "1", "factor on the atmosphere's density (0 = vacuum)", 0.0, SCALE_LIMIT),
    _real("C_A_scale", 1.0, "1", "factor on the database's axial force coefficient C_A",
          0.0, SCALE_LIMIT),
    _real("C_N_scale", 1.0, "1", "factor on the database's normal force coefficient C_N (> 0: without "
          "a normal force the centre of pressure is at infinity)", C_N_SCALE_MIN, SCALE_LIMIT),
    _real("C_m_scale", 1.0, "1",
          "factor on the database's pitching moment coefficient C_m (about its point)", 0.0, SCALE_LIMIT),
    _real("max_step", 0.02, "s",
          "longest RK4 substep; a communication step is split into equal substeps", 1.0e-6, 10.0),
    _real("latitude0", 0.0, "rad", "geodetic latitude of the start point (round Earth: origin of I0)",
          -math.pi / 2, math.pi / 2),
    _real("longitude0", 0.0, "rad", "longitude of the start point (round Earth: origin of I0)",
          -2 * math.pi, 2 * math.pi),
    _real("propellant_mass", 0.0, "kg",
          "propellant of the thrust motor at t = 0, on top of the dry m (0 = no motor: thrust "
          "is an axial force without mass flow)", 0.0, 1.0e9),
    _real("specific_impulse", 0.0, "s",
          "specific impulse of the motor: mass flow = thrust / (specific_impulse 9.80665 m/s2); "
          "must be > 0 with propellant", 0.0, 1.0e5),
    _real("propellant_station", 0.0, "m",
          "propellant's centre of mass from o along the axis, positive toward the nose "
          "(inside the body)", -1.0e3, 1.0e3),
    _real("propellant_kxx", 0.0, "m", "propellant's axial radius of gyration (0 = point mass)",
          0.0, 1.0e3),
    _real("propellant_k", 0.0, "m",
          "propellant's transverse radius of gyration about its own centre of mass (0 = point mass)",
          0.0, 1.0e3),
    _real("body_radius", WGS84.a, "m",
          "equatorial radius of the body when earth is sphere or ellipsoid", 1.0, 1.0e9),
    _real("body_flattening", WGS84.flattening, "1",
          "flattening (a - b) / a of the body when earth is ellipsoid", 0.0, 0.5),
    _real("body_gm", WGS84.gm, "m3/s2",
          "gravitational parameter GM of the body when earth is sphere or ellipsoid", 0.0, 1.0e21),
    _real("body_j2", WGS84.j2, "1",
          "second zonal harmonic J2 (unnormalised, on body_radius) when earth is ellipsoid", -0.1, 0.1),
    _real("body_rotation_rate", WGS84.omega, "rad/s",
          "rotation rate of the body (and its air) when earth is sphere or ellipsoid", -0.01, 0.01),
)
INPUTS = (
    Variable("thrust", "Real", "input", 0.0, "N",
             "thrust along n1 through o, held over a communication step (>= 0 with a motor)", -1.0e9, 1.0e9),
)
_STATE_TEXT = (
    "X of point o, inertial frame", "Y of point o, inertial frame",
    "Z of point o, inertial frame (down; altitude = -Z)", "yaw angle of the nonrolling frame",
    "pitch angle of the nonrolling frame", "axial velocity of o, N frame",
    "lateral velocity of o, N frame", "normal velocity of o, N frame", "body roll rate",
    "pitch rate of the N frame", "yaw rate of the N frame",
)
_OBSERVATION_TEXT = (
    "altitude of point o", "speed of point o", "total angle of attack", "Mach number",
    "dynamic pressure", "Knudsen number lambda / (density_scale L_kn) on the database's Kn length",
    "aerodynamic plus applied thrust force, n1 component", "aerodynamic force, n2 component",
    "aerodynamic force, n3 component", "centre of pressure from o, positive toward the nose",
    "(x_cm - x_cp) / vehicle length; > 0 statically stable",
    "geodetic latitude of o (flat Earth: latitude0)", "longitude of o (flat Earth: longitude0)",
    "flight-path angle of the velocity relative to the Earth, positive climbing",
    "heading of the velocity relative to the Earth, from north toward east",
    "aerodynamic force alone, n1 component (F_Ax - thrust_applied)",
    "thrust applied: the input while propellant is left (or always without a motor), else 0",
    "(F_Ax_aero + thrust_applied) / mass: the n1 reading of an accelerometer at the centre of mass",
    "current mass: dry m plus the propellant left",
    "propellant left", "current centre of mass from o, positive toward the nose",
    "current axial moment of inertia", "current transverse moment of inertia about point o",
)
STATE_OUTPUTS = tuple(_output(*row) for row in zip(STATE_NAMES, STATE_UNITS, _STATE_TEXT, strict=True))
OBSERVATION_OUTPUTS = tuple(_output(*row) for row in zip(OBSERVATION_NAMES, OBSERVATION_UNITS,
                                                          _OBSERVATION_TEXT, strict=True))
OTHER_PARAMETERS = (
    Variable("inverse_square_gravity", "Boolean", "parameter", True, "",
             "gravity g0 (R_e / (R_e + h))^2 when true, uniform g0 when false"),
    Variable("aero_database", "String", "parameter", "", "",
             "aero database: absolute path, or a file name in the FMU resources; "
             "empty = the bundled example sphere-cone"),
    Variable("earth", "String", "parameter", "flat", "",
             "Earth or body model: flat (the method's), spherical (non-rotating, inverse-square), "
             "wgs84 (rotating ellipsoid, J2), nesc_sphere, mars, or sphere / ellipsoid "
             "(the body_* parameters)"),
    Variable("atmosphere", "String", "parameter", "", "",
             "atmosphere table file: absolute path, or a file name in the FMU resources; "
             "empty = the bundled US Standard Atmosphere 1976"),
)
VARIABLES = REAL_PARAMETERS + INPUTS + STATE_OUTPUTS + OBSERVATION_OUTPUTS + OTHER_PARAMETERS
"""Every variable in value-reference order (value reference = index)."""
VALUE_REFERENCES = {variable.name: index for index, variable in enumerate(VARIABLES)}
UNITS = {variable.name: variable.unit for variable in VARIABLES if variable.kind == "Real"}
DEFAULTS = {variable.name: variable.default for variable in VARIABLES if variable.causality != "output"}
INITIAL_STATE_PARAMETERS = ("X0", "Y0", "h0", "psi0", "theta0", "u0", "v0", "w0", "p_bar0", "q0", "r0")


def limit_problem(variable: Variable, value: float) -> str | None:
    """Why `value` is not acceptable for `variable` (non-finite or outside its limits), or None."""
    if not math.isfinite(value):
        return f"{variable.name} = {value!r} is not finite"
    if variable.lower is not None and value < variable.lower:
        return f"{variable.name} = {value!r} must be >= {variable.lower!r} {variable.unit}".rstrip()
    if variable.upper is not None and value > variable.upper:
        return f"{variable.name} = {value!r} must be <= {variable.upper!r} {variable.unit}".rstrip()
    return None


def set_problem(vr: int, kind: str, initialized: bool) -> str | None:
    """Why setting value reference vr as a `kind` variable is refused, or None: an unknown
    reference, an output, a parameter once initialisation has ended (the native FMU's words)."""
    variable = VARIABLES[vr] if 0 <= vr < len(VARIABLES) else None
    if variable is None or variable.kind != kind:
        return f"value reference {vr} is not a{'n' if kind[0] in 'AEIOU' else ''} {kind} variable"
    if variable.causality == "output":
        return f"value reference {vr}: {variable.name} is an output and cannot be set"
    if variable.causality == "parameter" and initialized:
        return f"value reference {vr}: {variable.name} is a fixed parameter, set only before initialization ends"
    return None


def choice_problem(name: str, value: str) -> str | None:
    """Why a String parameter's value is not one of its choices, or None."""
    if name == "earth" and value not in EARTH_MODELS:
        return f"earth = {value!r} must be one of {', '.join(EARTH_MODELS)}"
    return None
