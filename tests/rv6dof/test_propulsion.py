"""Variable mass: the rocket equation in vacuum, burn-out, zero thrust against the merged
dry vehicle, the mass properties' closed form and the propulsion parameters' checks."""

import math

import numpy as np
import pytest

from rv6dof.assembly import ModelInputError
from rv6dof.gravity import STANDARD_GRAVITY
from rv6dof.integrator import advance_burning
from rv6dof.propulsion import LoadedMass, Propellant
from rv6dof.simulation import fly
from rv6dof.vehicle import MassProperties

from .helpers import example_model

DRY = {"m": 15.0, "x_cm": -0.05, "Ixx": 0.6, "I": 5.2}
MOTOR = {"propellant_mass": 5.0, "specific_impulse": 250.0, "propellant_station": -0.3,
         "propellant_kxx": 0.05, "propellant_k": 0.1}
VACUUM = {"density_scale": 0.0, "g0": 0.0, "q0": 0.0, "r0": 0.0, "u0": 100.0, "w0": 0.0}


def test_defaults_have_no_motor():
    model, _ = example_model()
    assert model.propellant is None and model.loaded_mass is None


@pytest.mark.parametrize("step, max_step", [(0.05, 0.01), (0.01, 0.02)])
def test_vacuum_constant_thrust_follows_the_rocket_equation_and_burns_out_on_time(step, max_step):
    """No air, no gravity, no rates: u' = T / m(t). Delta v = Isp g0 ln(m0 / m1) and the
    burn-out at m_p Isp g0 / T (12.2583125 s, inside a substep: split there)."""
    model, state0 = example_model(**DRY, **MOTOR, **VACUUM)
    thrust = 1000.0
    flight = fly(state0, model, step=step, max_step=max_step, n_steps=round(15.0 / step), thrust=thrust)
    exhaust = MOTOR["specific_impulse"] * STANDARD_GRAVITY
    assert STANDARD_GRAVITY == 9.80665
    assert flight.stop_reason is None
    burnout = MOTOR["propellant_mass"] * exhaust / thrust
    assert flight.burnout_time == pytest.approx(burnout, rel=1e-12)
    delta_v = flight.states[-1][5] - VACUUM["u0"]
    m0, m1 = DRY["m"] + MOTOR["propellant_mass"], DRY["m"]
    assert delta_v == pytest.approx(exhaust * math.log(m0 / m1), rel=1e-9)
    times = np.array(flight.times)
    left = np.array(flight.propellant)
    burning = times < burnout
    np.testing.assert_allclose(left[burning], MOTOR["propellant_mass"] - thrust / exhaust * times[burning],
                               rtol=0, atol=1e-12)
    assert np.all(left[~burning] == 0.0)
    coasting = [state[5] for time, state in zip(flight.times, flight.states, strict=True) if time > burnout]
    assert len(set(coasting)) == 1                 # thrust cut: u constant after burn-out
    assert all(state[9] == state[10] == state[6] == state[7] == 0.0 for state in flight.states)


def test_burnout_inside_a_substep_is_reported_within_the_step():
    model, state0 = example_model(**DRY, **MOTOR, **VACUUM)
    thrust = MOTOR["propellant_mass"] * MOTOR["specific_impulse"] * STANDARD_GRAVITY / 0.0123  # 12.3 ms burn
    result = advance_burning(state0, MOTOR["propellant_mass"], 0.05, 0.01, model, thrust)
    assert result.problem is None and result.propellant == 0.0
    assert result.burnout == pytest.approx(0.0123, rel=1e-12)


def test_zero_thrust_flies_exactly_like_the_dry_vehicle_with_the_merged_mass_properties():
    """A point-mass propellant at a station, no thrust: the merged rigid body, to 1e-12 of range."""
    start = {"q0": 0.02, "r0": 0.01, "theta0": math.radians(-22.0)}
    m_p, x_p = 2.0, 0.3
    loaded, state0 = example_model(**DRY, **start, propellant_mass=m_p, specific_impulse=250.0,
                                   propellant_station=x_p)
    merged_m = DRY["m"] + m_p
    merged = {"m": merged_m, "x_cm": (DRY["m"] * DRY["x_cm"] + m_p * x_p) / merged_m, "Ixx": DRY["Ixx"],
              "I": DRY["I"] + m_p * x_p * x_p}
    dry, dry_state0 = example_model(**merged, **start)
    assert dry_state0 == state0
    with_motor = np.array(fly(state0, loaded, step=0.01, n_steps=800).states)
    rigid = np.array(fly(state0, dry, step=0.01, n_steps=800).states)
    span = rigid.max(axis=0) - rigid.min(axis=0)
    assert np.all(span > 0)
    assert np.max(np.abs(with_motor - rigid) / span) < 1e-12


def test_loaded_mass_is_the_closed_form_combination():
    dry = MassProperties(15.0, -0.05, 0.6, 5.2)
    propellant = Propellant(5.0, 250.0, -0.3, 0.05, 0.1)
    loaded = LoadedMass(dry, propellant)
    assert loaded.properties(0.0) is dry and loaded.loaded(0.0) == (15.0, -0.05, 0.6, dry.I_cm)
    for m_p in (5.0, 2.5, 1e-3):
        m = 15.0 + m_p
        x_cm = (15.0 * -0.05 + m_p * -0.3) / m
        i_o = 5.2 + m_p * (0.1**2 + 0.3**2)
        now = loaded.properties(m_p)
        assert (now.m, now.x_cm, now.Ixx, now.I) == pytest.approx((m, x_cm, 0.6 + m_p * 0.05**2, i_o), rel=1e-15)
        assert loaded.loaded(m_p)[3] == pytest.approx(i_o - m * x_cm**2, rel=1e-14)


@pytest.mark.parametrize("values, expected", [
    ({"propellant_mass": -1.0}, "propellant_mass = -1.0 must be >= 0.0 kg"),
    ({"propellant_mass": 1.0, "specific_impulse": 0.0},
     "specific_impulse = 0.0 must be > 0 s when propellant_mass = 1.0 > 0"),
    ({"propellant_mass": 1.0, "specific_impulse": 200.0, "propellant_station": 0.95},
     "propellant_station = 0.95 m is outside the body"),
    ({"propellant_mass": 1.0, "specific_impulse": 200.0, "propellant_station": -0.62},
     "propellant_station = -0.62 m is outside the body"),
    ({"propellant_kxx": -0.1}, "propellant_kxx = -0.1 must be >= 0.0 m"),
    ({"propellant_k": float("nan")}, "propellant_k = nan is not finite"),
])
def test_bad_propulsion_parameters_are_refused_with_name_and_value(values, expected):
    with pytest.raises(ModelInputError) as caught:
        example_model(**values)
    assert any(expected in problem for problem in caught.value.problems), caught.value.problems


def test_the_body_reaches_from_the_nose_to_the_base():
    """The example database: L = 1.52 m, o 0.91 m behind the nose, so -0.61 <= x_p <= 0.91."""
    for station in (0.91, -0.61, 0.0):
        model, _ = example_model(propellant_mass=1.0, specific_impulse=200.0, propellant_station=station)
        assert model.propellant.station == station


def test_negative_thrust_with_a_motor_is_refused():
    model, state0 = example_model(**DRY, **MOTOR)
    with pytest.raises(ValueError, match=r"thrust = -1.0 N must be >= 0 N"):
        fly(state0, model, step=0.01, n_steps=3, thrust=-1.0)
