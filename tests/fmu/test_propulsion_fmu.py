"""build/RV6DOF.fmu with a motor: bit for bit against the direct core, the mass property
outputs against the closed form, burn-out logged once, bad propulsion input refused."""

import numpy as np
import pytest

from rv6dof.gravity import STANDARD_GRAVITY
from rv6dof.observations import observe
from rv6dof.simulation import fly

from .test_fmu import FMI_DISCARD, FMI_OK, LIGHT, START, _direct, _steps

MOTOR = {"propellant_mass": 1.5, "specific_impulse": 220.0, "propellant_station": -0.2,
         "propellant_kxx": 0.05, "propellant_k": 0.1}
THRUST = 400.0   # N: burns 1.5 kg in 1.5 * 220 * 9.80665 / 400 = 8.0905 s
BURNOUT = MOTOR["propellant_mass"] * MOTOR["specific_impulse"] * STANDARD_GRAVITY / THRUST


def _fly_fmu(run_probe, parameters, count, size=0.01):
    result = run_probe([{"op": "instantiate", "name": "a"},
                        {"op": "init", "name": "a", "parameters": parameters},
                        {"op": "step", "name": "a", "count": count, "size": size}])
    outputs, statuses = _steps(result)
    return result, outputs, statuses


def test_fmu_with_propellant_and_thrust_equals_the_direct_core_bit_for_bit(run_probe):
    parameters = {**LIGHT, **START, **MOTOR, "thrust": THRUST}
    result, outputs, statuses = _fly_fmu(run_probe, parameters, 1000)
    assert statuses == [FMI_OK] * 1000
    model, state0 = _direct({k: v for k, v in parameters.items() if k != "thrust"})
    flight = fly(state0, model, step=0.01, n_steps=1000, thrust=THRUST)
    assert flight.burnout_time == pytest.approx(BURNOUT, rel=1e-12)
    np.testing.assert_array_equal(outputs[:, :11], np.array(flight.states[1:]))
    names = result["output_names"]
    np.testing.assert_array_equal(outputs[:, names.index("propellant_remaining")], flight.propellant[1:])
    observed = np.array([observe(s, model, THRUST, 0.01 * (n + 1), p) for n, (s, p)
                         in enumerate(zip(flight.states[1:], flight.propellant[1:], strict=True))])
    np.testing.assert_allclose(outputs[:, 11:], observed, rtol=1e-15, atol=0)
    burnouts = [log["message"] for log in result["logs"] if "burnt out" in log["message"]]
    assert len(burnouts) == 1 and log_time(burnouts[0]) == pytest.approx(BURNOUT, rel=1e-12)
    column = {name: outputs[:, names.index(name)] for name in
              ("thrust_applied", "F_Ax", "F_Ax_aero", "mass", "axial_specific_force")}
    times = 0.01 * np.arange(1, 1001)
    np.testing.assert_array_equal(column["thrust_applied"], np.where(times < BURNOUT, THRUST, 0.0))
    np.testing.assert_array_equal(column["F_Ax"], column["F_Ax_aero"] + column["thrust_applied"])
    np.testing.assert_array_equal(column["axial_specific_force"], column["F_Ax"] / column["mass"])
    assert np.all(column["F_Ax_aero"] < 0)


def log_time(message: str) -> float:
    return float(message.split("at t = ")[1].split(" s")[0])


def test_mass_property_outputs_follow_the_closed_form_during_the_burn(run_probe):
    parameters = {**LIGHT, **START, **MOTOR, "thrust": THRUST}
    result, outputs, statuses = _fly_fmu(run_probe, parameters, 40, size=0.25)   # 0 ... 10 s
    assert statuses == [FMI_OK] * 40
    names = result["output_names"]
    exhaust = MOTOR["specific_impulse"] * STANDARD_GRAVITY
    dry_m, dry_x, dry_ixx, dry_i = LIGHT["m"], LIGHT["x_cm"], LIGHT["Ixx"], LIGHT["I"]
    x_p, kxx, k = MOTOR["propellant_station"], MOTOR["propellant_kxx"], MOTOR["propellant_k"]
    for n in (0, 3, 10, 20, 31, 39):           # 0.25 ... 10 s; burn-out at 8.09 s
        time = 0.25 * (n + 1)
        m_p = max(MOTOR["propellant_mass"] - THRUST / exhaust * time, 0.0)
        m = dry_m + m_p
        expected = {"mass": m, "propellant_remaining": m_p, "x_cm_now": (dry_m * dry_x + m_p * x_p) / m,
                    "Ixx_now": dry_ixx + m_p * kxx**2, "I_now": dry_i + m_p * (k**2 + x_p**2)}
        for name, value in expected.items():
            assert outputs[n, names.index(name)] == pytest.approx(value, rel=1e-12, abs=1e-13), (name, time)


def test_defaults_report_the_dry_vehicle_and_apply_the_thrust_input_as_before(run_probe):
    result, outputs, statuses = _fly_fmu(run_probe, {**LIGHT, **START, "thrust": 50.0}, 5)
    assert statuses == [FMI_OK] * 5
    names = result["output_names"]
    row = dict(zip(names, outputs[-1], strict=True))
    assert (row["mass"], row["x_cm_now"], row["Ixx_now"], row["I_now"]) == (
        LIGHT["m"], LIGHT["x_cm"], LIGHT["Ixx"], LIGHT["I"])
    assert row["propellant_remaining"] == 0.0 and row["thrust_applied"] == 50.0
    assert not any("burnt out" in log["message"] for log in result["logs"])


def test_negative_thrust_with_a_motor_is_refused_with_its_value(run_probe):
    result, _outputs, statuses = _fly_fmu(run_probe, {**LIGHT, **START, **MOTOR, "thrust": -20.0}, 3)
    assert statuses == [FMI_DISCARD]
    errors = [log["message"] for log in result["logs"] if log["status"] == 3]
    assert any("input thrust = -20.0 N must be >= 0 N for a motor" in message for message in errors), errors
