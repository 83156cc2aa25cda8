"""build/RV6DOF.fmu through fmpy, in a fresh interpreter, against the direct core."""

import json
import math
import zipfile

import numpy as np
import pytest

from orchestrator.builds.package import validate
from orchestrator.builds.pythonfmu import BASE_UNITS
from orchestrator.paths import ATMOSPHERE_TABLE, DEFAULT_AERO_DATABASE
from rv6dof.assembly import assemble
from rv6dof.frames import STATE_NAMES
from rv6dof.interface import DEFAULTS
from rv6dof.observations import OBSERVATION_NAMES, observe
from rv6dof.simulation import fly
from tests.fmu.bad_parameters import BAD_PARAMETERS, BAD_PROPULSION_PARAMETERS

FMI_OK, FMI_DISCARD = 0, 2
LIGHT = {"m": 14.996, "x_cm": -0.05, "Ixx": 0.6, "I": 5.2, "q0": 0.02, "r0": 0.01}
START = {"h0": 121920.0, "theta0": math.radians(-22.0), "u0": 7000 * math.cos(math.radians(3)),
         "w0": 7000 * math.sin(math.radians(3)), "p_bar0": 2 * math.pi}


def _direct(parameters):
    """(model, initial state) of the direct core for FMU parameter values (the core's assembly)."""
    return assemble({**parameters, "aero_database": str(DEFAULT_AERO_DATABASE)}, ATMOSPHERE_TABLE.parent)


def _steps(report, index=-1):
    return np.array(report["report"][index]["outputs"]), report["report"][index]["statuses"]


def test_build_validates_and_declares_units(fmu_path):
    assert validate(fmu_path) == []
    with zipfile.ZipFile(fmu_path) as archive:
        names = set(archive.namelist())
        description = archive.read("modelDescription.xml").decode()
    assert {"resources/rv6dof/dynamics.py", "resources/us1976.csv",
            "resources/example_sphere_cone.json", "resources/RV6DOF.py"} <= names
    from fmpy import read_model_description

    md = read_model_description(str(fmu_path))
    reals = [v for v in md.modelVariables if v.type == "Real"]
    assert all(v.unit in BASE_UNITS for v in reals)
    assert all(v.description for v in md.modelVariables)
    assert float(md.defaultExperiment.stepSize) == 0.01
    outputs = [v.name for v in md.modelVariables if v.causality == "output"]
    assert outputs == list(STATE_NAMES) + list(OBSERVATION_NAMES)
    assert "<UnitDefinitions>" in description


def test_fmu_runs_packed_physics_and_equals_direct_core(run_probe):
    parameters = {**LIGHT, **START}
    result = run_probe([{"op": "instantiate", "name": "a"},
                        {"op": "init", "name": "a", "parameters": parameters},
                        {"op": "step", "name": "a", "count": 400, "size": 0.01}])
    assert result["physics_file"].startswith(result["unzipped"])
    outputs, statuses = _steps(result)
    assert statuses == [FMI_OK] * 400

    model, state0 = _direct(parameters)
    flight = fly(state0, model, step=0.01, n_steps=400)
    direct = np.array(flight.states[1:])
    np.testing.assert_array_equal(outputs[:, :11], direct)     # same code, same steps: bit for bit
    observed = np.array([observe(s, model) for s in flight.states[1:]])
    np.testing.assert_allclose(outputs[:, 11:], observed, rtol=1e-15, atol=0)


def test_substeps_split_the_communication_step(run_probe):
    """A 0.04 s step with max_step 0.01 is four RK4 substeps of 0.01 s."""
    parameters = {**LIGHT, **START, "max_step": 0.01}
    result = run_probe([{"op": "instantiate", "name": "a"},
                        {"op": "init", "name": "a", "parameters": parameters},
                        {"op": "step", "name": "a", "count": 25, "size": 0.04},
                        {"op": "init", "name": "a", "reset": True, "parameters": parameters},
                        {"op": "step", "name": "a", "count": 100, "size": 0.01}])
    coarse, _ = _steps(result, 2)
    fine, _ = _steps(result, 4)
    np.testing.assert_allclose(coarse[:, :11], fine[3::4, :11], rtol=1e-13, atol=1e-9)


def test_reset_and_reinitialise_repeats_exactly(run_probe):
    parameters = {**LIGHT, **START}
    first = {"op": "init", "name": "a", "parameters": parameters}
    again = {**first, "reset": True}
    steps = {"op": "step", "name": "a", "count": 200, "size": 0.01}
    other = {"op": "init", "name": "a", "reset": True, "parameters": {"m": 149.96}}
    result = run_probe([{"op": "instantiate", "name": "a"}, first, steps, other, steps, again, steps])
    run1, _ = _steps(result, 2)
    run_other, _ = _steps(result, 4)
    run2, _ = _steps(result, 6)
    np.testing.assert_array_equal(run1, run2)
    assert not np.array_equal(run1, run_other)


def test_two_instances_do_not_interfere(run_probe):
    light = {**LIGHT, **START}
    heavy = {**START, "m": 149.96, "x_cm": 0.0, "Ixx": 2.56, "I": 22.477}
    alone = run_probe([{"op": "instantiate", "name": "a"},
                       {"op": "init", "name": "a", "parameters": light},
                       {"op": "step", "name": "a", "count": 150, "size": 0.01},
                       {"op": "instantiate", "name": "b"},
                       {"op": "init", "name": "b", "parameters": heavy},
                       {"op": "step", "name": "b", "count": 150, "size": 0.01}])
    ops = [{"op": "instantiate", "name": "a"}, {"op": "instantiate", "name": "b"},
           {"op": "init", "name": "a", "parameters": light},
           {"op": "init", "name": "b", "parameters": heavy}]
    for _ in range(150):
        ops += [{"op": "step", "name": "a", "count": 1, "size": 0.01},
                {"op": "step", "name": "b", "count": 1, "size": 0.01}]
    together = run_probe(ops)
    rows_a = np.array([r["outputs"][0] for r in together["report"][4::2]])
    rows_b = np.array([r["outputs"][0] for r in together["report"][5::2]])
    np.testing.assert_array_equal(rows_a, _steps(alone, 2)[0])
    np.testing.assert_array_equal(rows_b, _steps(alone, 5)[0])


def _bad_database(tmp_path, kind="BROKEN"):
    data = json.loads(DEFAULT_AERO_DATABASE.read_text())
    if kind == "BROKEN":
        del data["reference"]["area_m2"]
    else:
        data["coefficients"]["C_A"][0][0] = 1e300
    path = tmp_path / "broken.json"
    path.write_text(json.dumps(data))
    return path


@pytest.mark.parametrize("parameters, expected", BAD_PARAMETERS + BAD_PROPULSION_PARAMETERS)
def test_bad_parameters_log_an_error_and_refuse_to_step(run_probe, tmp_path, parameters, expected):
    if parameters.get("aero_database") in ("BROKEN", "HUGE"):
        parameters = {"aero_database": str(_bad_database(tmp_path, parameters["aero_database"]))}
    result = run_probe([{"op": "instantiate", "name": "bad"},
                        {"op": "init", "name": "bad", "parameters": parameters},
                        {"op": "step", "name": "bad", "count": 3, "size": 0.01}])
    assert result["report"][1]["status"] == FMI_OK
    _outputs, statuses = _steps(result)
    assert statuses == [FMI_DISCARD]
    errors = [log["message"] for log in result["logs"] if log["status"] == 3]
    assert any(expected in message for message in errors), errors
    assert any("refusing to step" in message for message in errors)


@pytest.mark.parametrize("parameters, expected", [
    ({"h0": 30.0}, "below the ground"),
    ({"theta0": math.radians(89.0), "q0": 1.0, "u0": 100.0, "w0": 0.0, "h0": 1e5},
     "singularity of the nonrolling frame"),
])
def test_leaving_the_domain_discards_and_keeps_last_good_outputs(run_probe, parameters, expected):
    result = run_probe([{"op": "instantiate", "name": "x"},
                        {"op": "init", "name": "x", "parameters": {**START, **parameters}},
                        {"op": "step", "name": "x", "count": 500, "size": 0.01},
                        {"op": "get", "name": "x"}])
    outputs, statuses = _steps(result, 2)
    assert statuses[-1] == FMI_DISCARD and set(statuses[:-1]) <= {FMI_OK}
    assert any(expected in log["message"] for log in result["logs"] if log["status"] == 3)
    last_good = outputs[-2] if len(outputs) > 1 else None
    final = np.array(result["report"][3]["outputs"])
    assert np.all(np.isfinite(final[:11]))
    if last_good is not None:
        np.testing.assert_array_equal(final[:11], last_good[:11])


def test_aero_scale_factors_reach_the_loads(run_probe):
    """C_A_scale = 2 doubles the axial force; C_N_scale = 0.5 halves the normal force."""
    parameters = {**LIGHT, **START}
    names = None
    runs = []
    for scales in ({}, {"C_A_scale": 2.0, "C_N_scale": 0.5}):
        result = run_probe([{"op": "instantiate", "name": "a"},
                            {"op": "init", "name": "a", "parameters": {**parameters, **scales}},
                            {"op": "get", "name": "a"}])
        names = result["output_names"]
        runs.append(np.array(result["report"][2]["outputs"]))
    nominal, scaled = runs
    f_x, f_z = names.index("F_Ax"), names.index("F_Az")
    assert scaled[f_x] == pytest.approx(2.0 * nominal[f_x], rel=1e-14)
    assert scaled[f_z] == pytest.approx(0.5 * nominal[f_z], rel=1e-14)
    assert nominal[f_x] < 0 and nominal[f_z] < 0      # drag rearward; w > 0 pushes toward -n3


def test_round_earth_through_the_fmu_equals_the_direct_core(run_probe, tmp_path):
    """NASA check-case 9 (WGS-84, J2, rotating air) flown by the FMU: the state and every
    output bit for bit or to round-off against the core, time-dependent longitude included."""
    from tests.rv6dof.nesc import CASES, SPHERE, sphere_database

    database = sphere_database(tmp_path / "sphere.json")
    parameters = {**SPHERE, **CASES["9"], "aero_database": str(database)}
    result = run_probe([{"op": "instantiate", "name": "a"},
                        {"op": "init", "name": "a", "parameters": parameters},
                        {"op": "step", "name": "a", "count": 300, "size": 0.1}])
    outputs, statuses = _steps(result)
    assert statuses == [FMI_OK] * 300
    model, state0 = assemble(parameters, ATMOSPHERE_TABLE.parent)
    flight = fly(state0, model, step=0.1, max_step=DEFAULTS["max_step"], n_steps=300)
    np.testing.assert_array_equal(outputs[:, :11], np.array(flight.states[1:]))
    observed = np.array([observe(s, model, 0.0, 0.1 * (n + 1)) for n, s in enumerate(flight.states[1:])])
    np.testing.assert_allclose(outputs[:, 11:], observed, rtol=1e-15, atol=1e-15)
    names = result["output_names"]
    assert outputs[-1, names.index("longitude")] == pytest.approx(math.radians(6.1647e-2), rel=1e-4)


def test_outputs_follow_the_thrust_input_set_after_a_read(run_probe, native_fmu_path):
    """read -> set thrust -> read: F_Ax and thrust_applied show the new input in both FMUs
    (before, the python FMU served the cached outputs of the old thrust)."""
    ops = [{"op": "instantiate", "name": "a"},
           {"op": "init", "name": "a", "parameters": {**LIGHT, **START}},
           {"op": "step", "name": "a", "count": 2, "size": 0.01},
           {"op": "get", "name": "a"},
           {"op": "set", "name": "a", "values": {"thrust": 500.0}},
           {"op": "get", "name": "a"}]
    for fmu in (None, native_fmu_path):
        result = run_probe(ops, fmu=fmu)
        names = result["output_names"]
        before, after = (np.array(result["report"][k]["outputs"]) for k in (3, 5))
        f_x = names.index("F_Ax")
        assert after[names.index("thrust_applied")] == 500.0
        assert after[f_x] == pytest.approx(before[f_x] + 500.0, rel=1e-12)


def test_a_bad_step_size_is_refused_without_fatal(run_probe):
    for size in (-0.01, float("nan"), 0.0):
        result = run_probe([{"op": "instantiate", "name": "a"},
                            {"op": "init", "name": "a", "parameters": {**LIGHT, **START}},
                            {"op": "step", "name": "a", "count": 1, "size": size}])
        _outputs, statuses = _steps(result)
        assert statuses == [FMI_DISCARD]
        assert any("communication step size" in log["message"] for log in result["logs"])


def test_after_a_failed_step_every_output_describes_the_last_good_state(run_probe):
    """The run that hits the ground: after the discarded step the derived outputs (altitude)
    belong to the published state, not to a substep the failed step reached."""
    result = run_probe([{"op": "instantiate", "name": "x"},
                        {"op": "init", "name": "x", "parameters": {**START, "h0": 30.0, "max_step": 0.001}},
                        {"op": "step", "name": "x", "count": 500, "size": 0.01},
                        {"op": "get", "name": "x"}])
    names = result["output_names"]
    _outputs, statuses = _steps(result, 2)
    assert statuses[-1] == FMI_DISCARD
    final = np.array(result["report"][3]["outputs"])
    assert final[names.index("altitude")] == -final[names.index("Z")]
