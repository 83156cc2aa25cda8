"""The core against closed-form solutions (docs/validation.md)."""

import math

import numpy as np
import pytest

from rv6dof.analytic_atmosphere import ConstantAtmosphere, ExponentialAtmosphere
from rv6dof.frames import dcm_nonrolling_to_inertial
from rv6dof.initial_state import initial_state
from rv6dof.simulation import fly

from .helpers import analytic_model, example_model

VACUUM = ConstantAtmosphere(rho=0.0)


def _axis_and_momentum(state, model):
    """Inertial unit axis n1 and angular momentum about the centre of mass."""
    c = np.array(dcm_nonrolling_to_inertial(state[3], state[4]))
    h_n = np.array([model.Ixx * state[8], model.I_cm * state[9], model.I_cm * state[10]])
    return c[:, 0], c @ h_n


@pytest.mark.parametrize("x_cm", [0.0, 0.1])
def test_torque_free_coning_and_precession(x_cm):
    """Hibbeler, torque-free motion: p_bar = 2 pi, |(q, r)| = 0.1, I_cm = 15, Ixx = 2.5
    gives theta_C = 5.45 deg and precession 1.052 rad/s, for any x_cm."""
    m = 150.0
    model = analytic_model(VACUUM, m=m, x_cm=x_cm, Ixx=2.5, I=15.0 + m * x_cm**2)
    state0 = (0.0, 0.0, -1e5, 0.0, 0.0, 100.0, 0.0, 0.0, 2 * math.pi, 0.1, 0.0)
    flight = fly(state0, model, step=0.01, n_steps=2000)
    assert flight.stop_reason is None
    states = np.array(flight.states)
    times = np.array(flight.times)

    assert np.ptp(states[:, 8]) == 0.0                       # p_bar exactly constant
    transverse = np.hypot(states[:, 9], states[:, 10])
    np.testing.assert_allclose(transverse, 0.1, rtol=1e-9)

    axes, momenta = zip(*(_axis_and_momentum(s, model) for s in flight.states), strict=True)
    momenta = np.array(momenta)
    np.testing.assert_allclose(momenta, np.broadcast_to(momenta[0], momenta.shape), rtol=0,
                               atol=1e-9 * np.linalg.norm(momenta[0]))

    h_hat = momenta[0] / np.linalg.norm(momenta[0])
    cone = np.degrees(np.arccos(np.array(axes) @ h_hat))
    expected_cone = math.degrees(math.atan(15.0 * 0.1 / (2.5 * 2 * math.pi)))
    assert expected_cone == pytest.approx(5.45, abs=0.005)
    np.testing.assert_allclose(cone, expected_cone, rtol=0, atol=1e-6)

    # Precession: azimuth of n1 about H advances at |H| / I_cm.
    e1 = np.cross(h_hat, [0.0, 0.0, 1.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(h_hat, e1)
    azimuth = np.unwrap(np.arctan2(np.array(axes) @ e2, np.array(axes) @ e1))
    rate = np.polyfit(times, azimuth, 1)[0]
    expected_rate = np.linalg.norm(momenta[0]) / 15.0
    assert expected_rate == pytest.approx(1.052, abs=5e-4)
    assert abs(rate) == pytest.approx(expected_rate, rel=1e-7)


def test_allen_eggers_ballistic_entry():
    """NACA 1381: V/V_E = exp(-rho0 H C_D A exp(-h/H) / (2 m sin|gamma|)), no lift or gravity."""
    rho0, scale_height, c_d, area, m = 1.225, 7200.0, 1.0, 0.19635, 5.0
    gamma, v_entry = math.radians(-25.0), 7000.0
    model = analytic_model(ExponentialAtmosphere(rho0, scale_height), m=m, Ixx=0.01, I=0.1,
                           C_A0=c_d, C_Na=0.0, C_ma=0.0, area=area)
    state0 = initial_state(altitude_m=120e3, speed=v_entry, flight_path_angle=gamma,
                           angle_of_attack=0.0)
    flight = fly(state0, model, step=0.01, stop_altitude=40e3)
    assert flight.stop_reason is None
    states = np.array(flight.states)
    altitude = -states[:, 2]
    speed = np.linalg.norm(states[:, 5:8], axis=1)
    k = rho0 * scale_height * c_d * area / (2 * m * abs(math.sin(gamma)))
    # V_E is the speed outside the atmosphere: the flight starts at 120 km, where
    # exp(-k e^(-h0/H)) = 1 - 2e-5, so compare against V(h) / V(h0).
    v_outside = v_entry / math.exp(-k * math.exp(-altitude[0] / scale_height))
    expected = v_outside * np.exp(-k * np.exp(-altitude / scale_height))
    assert speed[-1] / v_entry < 0.3                     # the test really decelerates
    np.testing.assert_allclose(speed, expected, rtol=2e-6)
    np.testing.assert_allclose(np.arctan2(states[:, 7], states[:, 5]), 0.0, atol=1e-12)

    deceleration = -np.gradient(speed, flight.times)
    peak = np.argmax(deceleration)
    assert deceleration[peak] == pytest.approx(
        v_outside**2 * abs(math.sin(gamma)) / (2 * math.e * scale_height), rel=1e-4)
    assert speed[peak] / v_outside == pytest.approx(math.exp(-0.5), abs=1e-3)


def test_small_pitch_oscillation_frequency_constant_density():
    """omega0^2 = -C_ma qbar A d / I_cm (Allen, NACA TN 4048); no drag, no damping,
    a very heavy body so the lift term of the equation vanishes."""
    rho, speed, c_ma, area, d, i_cm = 1e-3, 1000.0, -0.15, 0.19635, 0.5, 10.0
    model = analytic_model(ConstantAtmosphere(rho), m=1e9, Ixx=1.0, I=i_cm,
                           C_A0=0.0, C_Na=2.0, C_ma=c_ma, area=area, ref_length=d)
    state0 = initial_state(altitude_m=50e3, speed=speed, flight_path_angle=0.0,
                           angle_of_attack=math.radians(1.0))
    flight = fly(state0, model, step=0.01, n_steps=4000)
    states = np.array(flight.states)
    alpha = np.arctan2(states[:, 7], states[:, 5])
    times = np.array(flight.times)
    upward = np.where((alpha[:-1] < 0) & (alpha[1:] >= 0))[0]
    crossings = times[upward] - alpha[upward] * 0.01 / (alpha[upward + 1] - alpha[upward])
    period = np.mean(np.diff(crossings))
    omega0 = math.sqrt(-c_ma * 0.5 * rho * speed**2 * area * d / i_cm)
    assert len(crossings) >= 4
    assert 2 * math.pi / period == pytest.approx(omega0, rel=1e-4)
    assert np.max(np.abs(alpha)) == pytest.approx(math.radians(1.0), rel=1e-4)


def test_rk4_error_falls_with_fourth_power_of_step():
    """Halving the step divides the error against a fine reference by ~16."""
    model = analytic_model(ConstantAtmosphere(2e-4), m=15.0, x_cm=0.05, Ixx=0.25, I=1.5,
                           C_A0=0.1, C_Na=2.0, C_ma=-0.3, C_mq=-3.0, C_lp=-0.01)
    state0 = initial_state(altitude_m=80e3, speed=3000.0, flight_path_angle=math.radians(-20),
                           angle_of_attack=math.radians(5.0), p_bar=2 * math.pi, q=0.05, r=0.02)
    duration = 4.0

    def final(step):
        return np.array(fly(state0, model, step=step, n_steps=round(duration / step)).states[-1])

    reference = final(0.0025)
    coarse, fine = final(0.04), final(0.02)
    scale = np.maximum(np.abs(reference), 1.0)
    error_coarse = np.max(np.abs(coarse - reference) / scale)
    error_fine = np.max(np.abs(fine - reference) / scale)
    assert 14.0 < error_coarse / error_fine < 18.0


def test_rk4_keeps_fourth_order_through_the_tables():
    """The example's full-weight vehicle on the shipped atmosphere and aero tables:
    over three halvings of the step the error falls by 1/16 +- 25 % each time.

    With piecewise-linear tables the ratios were 0.05-0.22 (order lost at every
    grid line); the C1 interpolants restore fourth order.
    """
    model, state0 = example_model(q0=0.02, r0=0.01)
    grid, duration = 0.16, 15.36

    def flown(max_step):
        return np.array(fly(state0, model, step=grid, max_step=max_step,
                            n_steps=round(duration / grid)).states)

    reference = flown(grid / 64)
    scale = np.ptp(reference, axis=0)
    errors = [np.max(np.abs(flown(grid / 2**k) - reference) / scale) for k in range(4)]
    ratios = [fine / coarse for coarse, fine in zip(errors, errors[1:], strict=False)]
    assert all(abs(ratio * 16.0 - 1.0) <= 0.25 for ratio in ratios), (errors, ratios)
