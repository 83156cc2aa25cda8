"""The thrust law (rv6dof.thrust_law) and build/ThrustLaw.fmu through fmpy in a fresh
interpreter: the closed form, saturation, mode off, bad parameters and inputs refused."""

import zipfile

import pytest

from orchestrator.builds.package import validate
from orchestrator.builds.products import NATIVE_THRUST_LAW, THRUST_LAW, ensure
from orchestrator.builds.pythonfmu import BASE_UNITS
from rv6dof.thrust_law import input_problems, parameter_problems, thrust_command
from tests.conftest import simulated_in_fresh_interpreter

FMI_OK, FMI_DISCARD = 0, 2
# The light vehicle decelerates more than the reference: m a_ref - F_Ax_aero > 0.
CASES = [  # (a_ref m/s^2, F_Ax_aero N, mass kg, thrust_max N, expected N)
    (-20.0, -2000.0, 15.0, 1.0e4, 15.0 * -20.0 + 2000.0),   # 1700 N, the closed form
    (-20.0, -2000.0, 15.0, 1000.0, 1000.0),                 # saturated at thrust_max
    (-20.0, -100.0, 15.0, 1.0e4, 0.0),                      # would pull: clamped at 0
    (0.0, 0.0, 15.0, 1.0e4, 0.0),                           # vacuum
    (-3.5, -400.0, 14.0, 0.0, 0.0),                         # thrust_max 0
]


@pytest.fixture(scope="module")
def law_fmu():
    return ensure(THRUST_LAW).path


@pytest.mark.parametrize("which", ["python", "native"])
def test_a_host_runs_the_law_on_its_defaults_to_the_stop_time(which, law_fmu):
    """The default experiment, 0 to 15.5 s, to its end: thrust 0 throughout (no reference, the
    vehicle's default mass 149.96 kg). Before the fix the input mass started at 0, which the law
    refuses (mass must be > 0) at its first step, even in mode off: the run ended at 0 s."""
    fmu = law_fmu if which == "python" else ensure(NATIVE_THRUST_LAW).path
    result = simulated_in_fresh_interpreter(fmu, output_interval=0.1)     # the FMU's defaults: no input
    assert len(result["time"]) == 156 and result["time"][-1] == pytest.approx(15.5, abs=1e-9)
    assert set(result["thrust"]) == {0.0}


@pytest.mark.parametrize("a_ref, f_ax, mass, thrust_max, expected", CASES)
def test_drag_compensation_is_the_clamped_closed_form(a_ref, f_ax, mass, thrust_max, expected):
    assert thrust_command("drag_compensation", thrust_max, a_ref, f_ax, mass) == expected
    assert thrust_command("off", thrust_max, a_ref, f_ax, mass) == 0.0


def test_the_thrust_matches_the_axial_specific_force():
    """(F_Ax_aero + T) / m = a_ref whenever the law is not saturated."""
    a_ref, f_ax, mass = -12.3, -1234.5, 14.996
    thrust = thrust_command("drag_compensation", 1.0e4, a_ref, f_ax, mass)
    assert 0.0 < thrust < 1.0e4
    assert (f_ax + thrust) / mass == pytest.approx(a_ref, rel=1e-15)


def test_law_checks_name_the_value():
    assert parameter_problems("drag_compensation", 1.0) == []
    assert parameter_problems("boost", -1.0) == [
        "parameter mode = 'boost' must be one of drag_compensation, off",
        "parameter thrust_max = -1.0 must be >= 0.0 N"]
    assert input_problems(1.0, 2.0, 0.0) == ["input mass = 0.0 must be > 0 kg (connect the vehicle's output mass)"]
    assert input_problems(float("nan"), 2.0, 1.0) == ["input a_ref = nan is not finite"]


def test_build_validates_and_declares_units(law_fmu):
    assert validate(law_fmu) == []
    from fmpy import read_model_description

    md = read_model_description(str(law_fmu))
    variables = {v.name: v for v in md.modelVariables}
    assert {name: v.causality for name, v in variables.items()} == {
        "a_ref": "input", "F_Ax_aero": "input", "mass": "input", "thrust_max": "parameter",
        "thrust": "output", "mode": "parameter"}
    assert {name: v.unit for name, v in variables.items() if v.type == "Real"} == {
        "a_ref": "m/s2", "F_Ax_aero": "N", "mass": "kg", "thrust_max": "N", "thrust": "N"}
    assert all(v.unit in BASE_UNITS for v in variables.values() if v.type == "Real")
    with zipfile.ZipFile(law_fmu) as archive:
        assert {"resources/ThrustLaw.py", "resources/rv6dof/thrust_law.py"} <= set(archive.namelist())


def _thrust(result, index):
    return result["report"][index]["outputs"][result["output_names"].index("thrust")]


def test_fmu_reproduces_the_closed_form_and_saturates(run_probe, law_fmu):
    ops = [{"op": "instantiate", "name": "law"},
           {"op": "init", "name": "law", "parameters": {"thrust_max": 1000.0}}]
    for a_ref, f_ax, mass, _thrust_max, _expected in CASES[:4]:
        ops += [{"op": "set", "name": "law", "values": {"a_ref": a_ref, "F_Ax_aero": f_ax, "mass": mass}},
                {"op": "get", "name": "law"},                        # direct feedthrough
                {"op": "step", "name": "law", "count": 1, "size": 0.01}]
    result = run_probe(ops, fmu=law_fmu)
    assert result["report"][1]["status"] == FMI_OK
    for n, (a_ref, f_ax, mass, _thrust_max, _expected) in enumerate(CASES[:4]):
        assert _thrust(result, 3 + 3 * n) == thrust_command("drag_compensation", 1000.0, a_ref, f_ax, mass)
        assert result["report"][4 + 3 * n]["statuses"] == [FMI_OK]
    assert [_thrust(result, 3 + 3 * n) for n in range(4)] == [1000.0, 1000.0, 0.0, 0.0]


def test_fmu_mode_off_gives_no_thrust(run_probe, law_fmu):
    result = run_probe([{"op": "instantiate", "name": "law"},
                        {"op": "init", "name": "law", "parameters": {"mode": "off"}},
                        {"op": "set", "name": "law", "values": {"a_ref": -20.0, "F_Ax_aero": -2000.0, "mass": 15.0}},
                        {"op": "step", "name": "law", "count": 2, "size": 0.01}], fmu=law_fmu)
    rows = result["report"][3]["outputs"]
    assert result["report"][3]["statuses"] == [FMI_OK, FMI_OK] and [row[0] for row in rows] == [0.0, 0.0]


@pytest.mark.parametrize("parameters, inputs, expected", [
    ({"thrust_max": -1.0}, {}, "parameter thrust_max = -1.0 must be >= 0.0 N"),
    ({"mode": "boost"}, {}, "parameter mode = 'boost' must be one of drag_compensation, off"),
    ({}, {"mass": 0.0}, "input mass = 0.0 must be > 0 kg"),
    ({}, {"a_ref": float("inf")}, "input a_ref = inf is not finite"),
])
def test_fmu_bad_parameters_and_inputs_log_an_error_and_discard(run_probe, law_fmu, parameters, inputs, expected):
    values = {"a_ref": -20.0, "F_Ax_aero": -2000.0, "mass": 15.0, **inputs}
    result = run_probe([{"op": "instantiate", "name": "law"},
                        {"op": "init", "name": "law", "parameters": parameters},
                        {"op": "set", "name": "law", "values": values},
                        {"op": "step", "name": "law", "count": 3, "size": 0.01}], fmu=law_fmu)
    assert result["report"][1]["status"] == FMI_OK
    step = result["report"][3]
    assert step["statuses"] == [FMI_DISCARD] and step["outputs"][0] == [0.0]
    errors = [log["message"] for log in result["logs"] if log["status"] == 3]
    assert any(expected in message for message in errors), errors
