"""The round Earth models (rv6dof.earth): equilibria, conserved quantities, and a flat
model left exactly as it was."""

import csv
import math

import numpy as np
import pytest

from rv6dof.assembly import ModelInputError, assemble
from rv6dof.earth import WGS84_A, WGS84_GM, WGS84_J2, WGS84_OMEGA, from_centre, geodetic
from rv6dof.frames import dcm_nonrolling_to_inertial
from rv6dof.observations import OBSERVATION_NAMES, observe
from rv6dof.simulation import fly

from .helpers import ATMOSPHERE_DIR, EXAMPLE_AERO, example_model

REFERENCE = ATMOSPHERE_DIR.parents[1] / "tests" / "reference" / "example_trajectories.csv"
BALL = dict(m=10.0, x_cm=0.0, Ixx=1.0, I=1.0, p_bar0=0.0, q0=0.0, r0=0.0, theta0=0.0,
            density_scale=0.0, aero_database=str(EXAMPLE_AERO))


def _model(**values):
    return assemble({**BALL, **values}, ATMOSPHERE_DIR)


def _inertial(state):
    """(position from the start frame's origin, inertial velocity), I0 components."""
    c = np.array(dcm_nonrolling_to_inertial(state[3], state[4]))
    return np.array(state[:3]), c @ np.array(state[5:8])


def test_flat_model_is_unchanged_bit_for_bit():
    """The example's target against the reference file written before the round models."""
    model, state0 = example_model(q0=0.02, r0=0.01)
    with REFERENCE.open(newline="") as stream:
        rows = [row for row in csv.reader(line for line in stream if not line.startswith("#"))]
    header, data = rows[0], np.array(rows[1:], dtype=float)
    columns = [header.index(f"target_{name}") for name in
               ("X", "Y", "Z", "psi", "theta", "u", "v", "w", "p_bar", "q", "r")]
    flight = fly(state0, model, step=0.01, n_steps=len(data) - 1)
    np.testing.assert_array_equal(np.array(flight.states), data[:, columns])


def test_at_rest_over_the_rotating_earth_stays_at_rest():
    """The WGS-84 model's relative equilibrium: on the equator at the geostationary
    radius, omega^2 r = GM/r^2 (1 + 1.5 J2 (a/r)^2), a body at rest relative to the
    Earth stays at rest (one hour in vacuum)."""
    r = (WGS84_GM / WGS84_OMEGA**2) ** (1 / 3)
    for _ in range(50):
        r = (WGS84_GM * (1 + 1.5 * WGS84_J2 * (WGS84_A / r) ** 2) / WGS84_OMEGA**2) ** (1 / 3)
    model, state0 = _model(earth="wgs84", latitude0=0.0, longitude0=1.2, h0=r - WGS84_A,
                           u0=0.0, v0=0.0, w0=0.0, max_step=1.0)
    flight = fly(state0, model, step=10.0, n_steps=360)
    names = OBSERVATION_NAMES
    start = dict(zip(names, observe(flight.states[0], model, 0.0, 0.0), strict=True))
    end = dict(zip(names, observe(flight.states[-1], model, 0.0, 3600.0), strict=True))
    assert end["altitude"] == pytest.approx(start["altitude"], abs=1e-4)      # m, of 35,786 km
    assert end["latitude"] == pytest.approx(0.0, abs=1e-13)
    assert end["longitude"] == pytest.approx(1.2, abs=1e-12)
    assert end["speed"] == pytest.approx(0.0, abs=1e-6)                       # m/s relative


def _potential(model, position):
    """J2 potential (m^2/s^2): -GM/r [1 - J2 (a/r)^2 (3 sin^2(phi_c) - 1) / 2]."""
    earth = model.earth
    rho = np.array(from_centre(earth, tuple(position)))
    r = np.linalg.norm(rho)
    sin_c = float(np.dot(rho, earth.k)) / r
    return -earth.gm / r * (1 - earth.j2 * (earth.a / r) ** 2 * (3 * sin_c**2 - 1) / 2)


@pytest.mark.parametrize("earth", ["spherical", "wgs84"])
def test_energy_and_jacobi_integral_are_conserved_in_vacuum(earth):
    """Vacuum, suborbital arc at 45 deg latitude for 600 s: the inertial energy
    1/2 |v|^2 + U and, in the frame turning with the Earth, the Jacobi integral
    1/2 |v_rel|^2 + U - 1/2 |omega x rho|^2 stay constant to 1e-11 (relative)."""
    model, state0 = _model(earth=earth, latitude0=math.radians(45), longitude0=0.4, h0=100e3,
                           psi0=0.7, theta0=0.3, u0=3000.0, w0=-100.0, max_step=0.05)
    flight = fly(state0, model, step=1.0, n_steps=600)
    omega = model.earth.omega * np.array(model.earth.k)
    energies, jacobi = [], []
    for state in flight.states:
        position, velocity = _inertial(state)
        rho = np.array(from_centre(model.earth, tuple(position)))
        relative = velocity - np.cross(omega, rho)
        u = _potential(model, position)
        energies.append(0.5 * velocity @ velocity + u)
        jacobi.append(0.5 * relative @ relative + u - 0.5 * np.cross(omega, rho) @ np.cross(omega, rho))
    for series in (energies, jacobi):
        series = np.array(series)
        assert np.max(np.abs(series - series[0])) <= 1e-11 * abs(series[0])


def test_geodetic_conversion_round_trips():
    """Heikkinen's closed form against the forward map lat, h -> (p, z) on WGS-84."""
    model, _ = _model(earth="wgs84")
    earth = model.earth
    for latitude in np.radians([-89.9, -60.0, -12.5, 0.0, 33.3, 71.0, 89.99]):
        for altitude in (-100.0, 0.0, 9144.0, 400e3, 36e6):
            n = earth.a / math.sqrt(1 - earth.e2 * math.sin(latitude) ** 2)
            p = (n + altitude) * math.cos(latitude)
            z = (n * (1 - earth.e2) + altitude) * math.sin(latitude)
            k = np.array(earth.k)
            equator = np.cross(k, [0.0, 1.0, 0.0])
            equator /= np.linalg.norm(equator)
            lat, h = geodetic(earth, tuple(p * equator + z * k))
            assert lat == pytest.approx(latitude, abs=1e-12)
            assert h == pytest.approx(altitude, abs=1e-6)


@pytest.mark.parametrize("values, expected", [
    ({"earth": "round"}, "earth = 'round' must be one of flat, spherical, wgs84"),
    ({"latitude0": 2.0}, "latitude0 = 2.0 must be <= 1.5707963267948966 rad"),
])
def test_bad_earth_parameters_are_refused(values, expected):
    with pytest.raises(ModelInputError, match=expected):
        _model(**values)
