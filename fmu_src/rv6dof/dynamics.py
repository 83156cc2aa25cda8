"""Equations of motion of an axisymmetric vehicle in the nonrolling frame.

Source: docs/equations.md (method Eq. 6, translational; Eq. 7,
rotational, derived), state layout as in `rv6dof.frames`:

    (X, Y, Z)' = C(psi, theta) (u, v, w),  psi' = r / cos(theta),  theta' = q
    p_bar' = M_Ax / Ixx
    q'     = (M_Ay + x_cm F_Az - Ixx p_bar r) / I_cm + p r
    r'     = (M_Az - x_cm F_Ay + Ixx p_bar q) / I_cm - p q
    u'     = F_Ax/m + g_x - q w + r v + x_cm (q^2 + r^2)
    v'     = F_Ay/m + g_y - r u + p w - x_cm (r' + p q)
    w'     = F_Az/m + g_z - p v + q u + x_cm (q' - p r)
with p = -r tan(theta); on the flat Earth g_x = -g sin(theta), g_y = 0,
g_z = g cos(theta), on a round one gravity and the air's velocity come from
rv6dof.earth (docs/equations.md, "Earth models").
(r' + p q) and (q' - p r) are the brackets of the rotational equations over
I_cm, so v' and w' use those brackets directly.
"""

from math import cos, sin

from .earth import RoundEarth, air_velocity, from_centre, geodetic, gravitation
from .gravity import gravity
from .loads import air_data_and_loads
from .model import FlightModel


def state_derivative(state, model: FlightModel, thrust: float = 0.0,
                     mass: tuple[float, float, float, float] | None = None) -> tuple[float, ...]:
    """dx/dt for x = (X, Y, Z, psi, theta, u, v, w, p_bar, q, r), SI units.

    thrust (N) acts along n1. mass: the current (m, x_cm, Ixx, I_cm) of a vehicle
    burning propellant (rv6dof.propulsion.LoadedMass); None = the model's own
    (dry) mass properties. Pure: no side effects, no I/O.
    """
    x, y, z, psi, theta, u, v, w, p_bar, q, r = state
    cos_psi, sin_psi = cos(psi), sin(psi)
    cos_th, sin_th = cos(theta), sin(theta)
    tan_th = sin_th / cos_th
    p = -r * tan_th
    v_heading = cos_th * u + sin_th * w  # horizontal velocity along psi, common to C's first two rows

    if model.earth is None:  # flat Earth: gravity g(h) along i3, h = -Z, air at rest in I
        altitude = -z
        g = gravity(altitude, model.g0, model.inverse_square_gravity)
        g_x, g_y, g_z = -g * sin_th, 0.0, g * cos_th
        u_air, v_air, w_air = u, v, w
    else:
        altitude, (g_x, g_y, g_z), (u_air, v_air, w_air) = round_earth_terms(
            model.earth, (x, y, z), (cos_psi, sin_psi, cos_th, sin_th), (u, v, w), v_heading)

    if model.has_aero:
        (f_x, f_y, f_z, m_x, m_y, m_z, _speed, _qbar, _alpha, _log10_kn,
         _coefficients) = air_data_and_loads(altitude, u_air, v_air, w_air, p_bar, q, r, thrust, model)
    else:
        f_x, f_y, f_z, m_x, m_y, m_z = thrust, 0.0, 0.0, 0.0, 0.0, 0.0

    if mass is None:
        m, x_cm, i_xx, i_cm = model.m, model.x_cm, model.Ixx, model.I_cm
    else:
        m, x_cm, i_xx, i_cm = mass
    spin_momentum = i_xx * p_bar
    pitch_bracket = (m_y + x_cm * f_z - spin_momentum * r) / i_cm  # q' - p r
    yaw_bracket = (m_z - x_cm * f_y + spin_momentum * q) / i_cm  # r' + p q
    return (
        cos_psi * v_heading - sin_psi * v,
        sin_psi * v_heading + cos_psi * v,
        -sin_th * u + cos_th * w,
        r / cos_th,
        q,
        f_x / m + g_x - q * w + r * v + x_cm * (q * q + r * r),
        f_y / m + g_y - r * u + p * w - x_cm * yaw_bracket,
        f_z / m + g_z - p * v + q * u + x_cm * pitch_bracket,
        m_x / i_xx,
        pitch_bracket + p * r,
        yaw_bracket - p * q,
    )


def round_earth_terms(earth: RoundEarth, position, trig, velocity_n, v_heading):
    """(altitude m, gravity in N m/s^2, velocity relative to the air in N m/s) on a round Earth.

    position: (X, Y, Z) of o in I0 (m); trig: (cos psi, sin psi, cos theta, sin
    theta); velocity_n: (u, v, w); v_heading = cos(theta) u + sin(theta) w.
    Vectors go from N to I0 with C(psi, theta) and back with its transpose.
    """
    cos_psi, sin_psi, cos_th, sin_th = trig
    u, v, w = velocity_n
    rho = from_centre(earth, position)
    _latitude, altitude = geodetic(earth, rho)
    velocity = (cos_psi * v_heading - sin_psi * v, sin_psi * v_heading + cos_psi * v, -sin_th * u + cos_th * w)
    return altitude, _to_n(gravitation(earth, rho), trig), _to_n(air_velocity(earth, rho, velocity), trig)


def _to_n(vector, trig) -> tuple[float, float, float]:
    """N components C(psi, theta)^T x of a vector with I0 components x."""
    cos_psi, sin_psi, cos_th, sin_th = trig
    x, y, z = vector
    along = cos_psi * x + sin_psi * y  # horizontal component along psi
    return (cos_th * along - sin_th * z, -sin_psi * x + cos_psi * y, sin_th * along + cos_th * z)
