"""build/RV6DOF_native.fmu against build/RV6DOF.fmu: the same numbers, statuses and messages.

Both FMUs run through fmpy in fresh interpreters (tests/fmu/probe.py), the
Python one on the physics packed in its resources. The C core mirrors the
Python core operation for operation and calls the same libm, so the outputs
agree bit for bit; `_assert_twins` also states the weaker contract (1e-12 of
each channel's range) in its failure message.
"""

import json
import math
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from orchestrator.io.native_tables import convert_aero_database, convert_atmosphere_table
from orchestrator.paths import DEFAULT_AERO_DATABASE
from rv6dof.aero_database import analytic_database
from rv6dof.interface import OBSERVATION_OUTPUTS, STATE_OUTPUTS, VALUE_REFERENCES
from tests.conftest import PROBE
from tests.fmu.bad_parameters import BAD_PARAMETERS, BAD_PROPULSION_PARAMETERS
from tests.rv6dof.nesc import CASES as NESC_CASES
from tests.rv6dof.nesc import SPHERE, sphere_database

FMI_OK, FMI_DISCARD, FMI_ERROR = 0, 2, 3
STEPS, STEP = 1559, 0.01   # the example: 400,000 ft down to 245,000 ft
LIGHT = {"m": 14.9843, "x_cm": -0.125, "Ixx": 0.5996, "I": 6.2341}
CASES = {
    "target": {},
    "light": LIGHT,
    "light_rates": {**LIGHT, "q0": 0.02, "r0": 0.01},
    "vacuum_offset_cm": {"density_scale": 0.0, "x_cm": 0.05, "q0": 0.01, "r0": -0.02},
    "station_0_80": {**LIGHT, "reference_station": 0.80, "r0": 0.01},
    "dispersed_aero": {**LIGHT, "C_A_scale": 1.1, "C_N_scale": 0.9, "C_m_scale": 1.05, "q0": 0.01},
    "dense": {"density_scale": 1.3, "r0": 0.01},
    "uniform_gravity_thin_steps": {"inverse_square_gravity": False, "max_step": 0.0025, "q0": 0.03},
    "thrust": {**LIGHT, "thrust": 2000.0, "q0": 0.01},
    "thrust_beyond_limit": {"thrust": 1e10},
    "domain_exit_ground": {"h0": 30.0},
    "domain_exit_singularity": {"theta0": math.radians(89.0), "q0": 1.0, "u0": 100.0, "w0": 0.0, "h0": 1e5},
    "empty_earth_reads_flat": {"earth": "", "latitude0": 0.25, "longitude0": -0.5},
}
OUTPUT_NAMES = [v.name for v in STATE_OUTPUTS + OBSERVATION_OUTPUTS]
# A motor: 1.5 kg at 400 N burns out at 1.5 * 220 * 9.80665 / 400 = 8.0905 s, inside a step.
MOTOR = {"propellant_mass": 1.5, "specific_impulse": 220.0, "propellant_station": -0.2,
         "propellant_kxx": 0.05, "propellant_k": 0.1}
CASES.update({
    "burn_through_burnout": {**LIGHT, **MOTOR, "thrust": 400.0, "q0": 0.01, "r0": 0.01},
    "burn_spinning_thin_steps": {**MOTOR, "thrust": 3000.0, "p_bar0": 2.0, "q0": 0.02, "max_step": 0.003},
    "merged_mass_zero_thrust": {**LIGHT, **MOTOR, "q0": 0.02},
    "burn_round_earth": {**LIGHT, **MOTOR, "thrust": 400.0, "earth": "wgs84", "latitude0": 0.5, "r0": 0.01},
    "burn_vacuum": {**LIGHT, **MOTOR, "thrust": 400.0, "density_scale": 0.0, "q0": 0.01},
    "negative_thrust_with_propellant": {**LIGHT, **MOTOR, "thrust": -20.0},
    "negative_thrust_without_propellant": {**LIGHT, "thrust": -20.0},
})
# Round Earth: the example vehicle, and NASA check-cases 1 and 9 (the sphere, which needs its
# own database) flown until they land: {case: (parameters, steps, uses the sphere database)}.
ROUND_CASES = {
    "spherical": ({**LIGHT, "earth": "spherical", "latitude0": 0.3, "longitude0": 2.0, "psi0": 0.7,
                   "q0": 0.02, "r0": 0.01}, STEPS, False),
    "wgs84_example": ({"earth": "wgs84", "latitude0": 0.5, "longitude0": -1.0}, STEPS, False),
    "wgs84_polar_thin_steps": ({**LIGHT, "earth": "wgs84", "latitude0": -1.4, "longitude0": 6.0,
                                "psi0": 2.5, "max_step": 0.004, "r0": 0.01}, STEPS, False),
    "nesc_1": ({**SPHERE, **NESC_CASES["1"]}, 4400, True),    # dragless drop, lands at 43.3 s
    "nesc_9": ({**SPHERE, **NESC_CASES["9"]}, 5200, True),    # C_D = 0.1 from the ground, lands at 51.6 s
    # the other bodies (rv6dof.bodies): presets and custom shapes, off the equator and turning
    "preset_nesc_sphere": ({**LIGHT, "earth": "nesc_sphere", "latitude0": 0.4, "longitude0": 1.0, "psi0": 0.3,
                            "r0": 0.01}, STEPS, False),
    "preset_mars": ({**LIGHT, "earth": "mars", "latitude0": -0.3, "longitude0": 2.5, "psi0": 1.2, "q0": 0.01},
             STEPS, False),
    "custom_sphere": ({"earth": "sphere", "body_radius": 5.0e6, "body_gm": 3.0e14,
                       "body_rotation_rate": -2.0e-4, "body_flattening": 0.2, "body_j2": 0.05,
                       "latitude0": 0.7, "psi0": 2.0}, STEPS, False),
    "custom_ellipsoid": ({**LIGHT, "earth": "ellipsoid", "body_radius": 4.0e6, "body_flattening": 0.02,
                          "body_gm": 2.0e14, "body_j2": 4.0e-3, "body_rotation_rate": 1.0e-4,
                          "latitude0": 1.0, "longitude0": -2.0, "psi0": -0.5}, STEPS, False),
}


def _program(cases, steps=STEPS):
    ops = []
    for name, parameters in cases.items():
        ops += [{"op": "instantiate", "name": name},
                {"op": "init", "name": name, "parameters": parameters},
                {"op": "step", "name": name, "count": steps, "size": STEP}]
    return ops


def _runs(report, cases):
    """{case: (init status, step statuses, outputs array)} from a probe report."""
    runs = {}
    for k, name in enumerate(cases):
        init, step = report["report"][3 * k + 1], report["report"][3 * k + 2]
        runs[name] = (init["status"], step["statuses"], np.array(step["outputs"]))
    return runs


def _errors(report, instance):
    return [log["message"] for log in report["logs"] if log["instance"] == instance and log["status"] == FMI_ERROR]


def _infos(report, instance):
    """The instance's fmi2OK messages (the burn-out)."""
    return [log["message"] for log in report["logs"] if log["instance"] == instance and log["status"] == FMI_OK]


def _assert_twins(python, native, names):
    """Same shape, NaN where the other has NaN, and equal bit for bit (within 1e-12 of the range)."""
    assert python.shape == native.shape
    for i, name in enumerate(names):
        a, b = python[:, i], native[:, i]
        finite = np.isfinite(a)
        np.testing.assert_array_equal(finite, np.isfinite(b), err_msg=name)
        span = np.ptp(a[finite]) if finite.any() else 0.0
        worst = np.max(np.abs(a[finite] - b[finite]), initial=0.0)
        assert np.array_equal(a, b, equal_nan=True), (
            f"{name}: max difference {worst:.3e} = {worst / span if span else worst:.3e} of its range")


@pytest.fixture(scope="module")
def matrix(run_probe, native_fmu_path):
    python = run_probe(_program(CASES))
    native = run_probe(_program(CASES), fmu=native_fmu_path)
    return python, native


@pytest.mark.parametrize("case", list(CASES))
def test_native_flies_every_case_like_the_python_fmu(matrix, case):
    python, native = matrix
    assert native["physics_file"] is None      # no Python physics in the native FMU's process
    init_p, statuses_p, outputs_p = _runs(python, CASES)[case]
    init_n, statuses_n, outputs_n = _runs(native, CASES)[case]
    assert (init_n, statuses_n) == (init_p, statuses_p)
    assert len(outputs_n) >= (STEPS if statuses_p == [FMI_OK] * STEPS else 1)
    _assert_twins(outputs_p, outputs_n, python["output_names"])
    assert python["output_names"] == native["output_names"] == OUTPUT_NAMES and len(OUTPUT_NAMES) == 34
    assert _errors(native, case) == _errors(python, case)
    assert _infos(native, case) == _infos(python, case)


def test_the_flat_earth_reports_the_start_point(matrix):
    outputs = _runs(matrix[1], CASES)["empty_earth_reads_flat"][2]
    latitude, longitude = OUTPUT_NAMES.index("latitude"), OUTPUT_NAMES.index("longitude")
    assert set(outputs[:, latitude]) == {0.25} and set(outputs[:, longitude]) == {-0.5}
    np.testing.assert_array_equal(np.delete(outputs, [latitude, longitude], axis=1),
                                  np.delete(_runs(matrix[1], CASES)["target"][2], [latitude, longitude], axis=1))


def _round_program(database):
    ops = []
    for name, (parameters, steps, sphere) in ROUND_CASES.items():
        ops += [{"op": "instantiate", "name": name},
                {"op": "init", "name": name, "parameters": {**parameters, **(
                    {"aero_database": str(database)} if sphere else {})}},
                {"op": "step", "name": name, "count": steps, "size": STEP}]
    return ops


@pytest.fixture(scope="module")
def round_matrix(run_probe, native_fmu_path, tmp_path_factory):
    """Both FMUs on the round-Earth cases, each given the sphere database in its form."""
    folder = tmp_path_factory.mktemp("round")
    database = sphere_database(folder / "sphere.json")
    converted = convert_aero_database(database, folder / "sphere.txt")
    return run_probe(_round_program(database)), run_probe(_round_program(converted), fmu=native_fmu_path)


@pytest.mark.parametrize("case", list(ROUND_CASES))
def test_native_flies_the_round_earth_like_the_python_fmu(round_matrix, case):
    python, native = round_matrix
    assert native["physics_file"] is None
    init_p, statuses_p, outputs_p = _runs(python, ROUND_CASES)[case]
    init_n, statuses_n, outputs_n = _runs(native, ROUND_CASES)[case]
    assert (init_n, statuses_n) == (init_p, statuses_p)
    _assert_twins(outputs_p, outputs_n, OUTPUT_NAMES)
    assert _errors(native, case) == _errors(python, case)
    steps = ROUND_CASES[case][1]
    if case.startswith("nesc"):   # flown to the ground: the round-Earth domain exit, same words
        assert 4000 < len(statuses_n) < steps and statuses_n[-1] == FMI_DISCARD
        assert re.fullmatch(r"\S+: stopped at t = [0-9.]+ s: altitude -[0-9]+\.[0-9]{3} m is below the ground "
                            r"\(0 m\)", _errors(native, case)[-1])
    else:
        assert statuses_n == [FMI_OK] * steps
    track = outputs_n[:, [OUTPUT_NAMES.index(n) for n in ("latitude", "longitude", "flight_path_angle", "heading")]]
    if case.startswith("nesc"):   # on the equator, flying east or falling: it stays there (latitude
        # within 1e-18 rad), while longitude and flight-path angle change
        assert np.all(np.abs(track[:, 0]) < 1e-18) and np.all(np.ptp(track[:, 1:3], axis=0) > 0.0)
    else:                  # the ground track moves: latitude, longitude, flight-path angle, heading
        assert np.all(np.ptp(track, axis=0) > 0.0), case


def test_wgs84_start_point_and_rotation(round_matrix):
    """At t = 0 the ground track is the start point; the Earth's rotation is in the inertial velocity."""
    outputs = _runs(round_matrix[1], ROUND_CASES)["wgs84_example"][2]
    first = dict(zip(OUTPUT_NAMES, outputs[0], strict=True))
    assert first["latitude"] == pytest.approx(0.5, abs=1e-4)       # one step in
    assert first["longitude"] == pytest.approx(-1.0, abs=1e-4)
    dropped = _runs(round_matrix[1], ROUND_CASES)["nesc_1"][2]
    # case 1 starts at rest relative to the Earth: its inertial v is omega_e r cos(latitude) east
    v = dropped[0, OUTPUT_NAMES.index("v")]
    assert v == pytest.approx(7.292115e-5 * (6378137.0 + 9144.0), rel=1e-3)


def test_domain_exits_discard_with_the_same_reason(matrix):
    python, native = matrix
    for case, reason in (("domain_exit_ground", "below the ground"),
                         ("domain_exit_singularity", "singularity of the nonrolling frame")):
        statuses = _runs(native, CASES)[case][1]
        assert statuses[-1] == FMI_DISCARD and set(statuses[:-1]) <= {FMI_OK}
        assert any(reason in message for message in _errors(native, case))


def _converted(tmp_path, edit):
    """The default database converted for the native FMU, with one edit to its text."""
    path = tmp_path / "edited.txt"
    convert_aero_database(DEFAULT_AERO_DATABASE, path)
    path.write_text(edit(path.read_text()))
    return path


def _bad_json(tmp_path, kind):
    data = json.loads(DEFAULT_AERO_DATABASE.read_text())
    if kind == "BROKEN":
        del data["reference"]["area_m2"]
    else:
        data["coefficients"]["C_A"][0][0] = 1e300
    path = tmp_path / f"{kind.lower()}.json"
    path.write_text(json.dumps(data))
    return path


FILE_CASES = ("BROKEN", "HUGE")  # databases the FMU test writes; the JSON/text twins have their own cases
BAD = [case for case in BAD_PARAMETERS if case[0].get("aero_database") not in FILE_CASES] + [
    ({"m": -1.0, "theta0": 2.0, "thrust": -1e10}, "theta0 = 2.0 must be <= 1.5707963267948966 rad"),
    ({"earth": "round"}, "parameter earth = 'round' must be one of flat, spherical, wgs84"),
    ({"earth": "WGS84", "m": -1.0}, "parameter m = -1.0 must be >= 1e-06 kg; parameter earth = 'WGS84' must be"),
    ({"earth": "it's \"x\"\n"}, "parameter earth = 'it\\'s \"x\"\\n' must be one of flat, spherical, wgs84"),
    ({"earth": "wgs84", "latitude0": 2.0}, "latitude0 = 2.0 must be <= 1.5707963267948966 rad"),
    ({"earth": "spherical", "h0": 2e8}, "h0 = 200000000.0 must be <= 100000000.0 m"),
    ({"earth": "Mars"}, "parameter earth = 'Mars' must be one of flat, spherical, wgs84, nesc_sphere, mars, "
                        "sphere, ellipsoid"),
    ({"earth": "ellipsoid", "body_flattening": 0.6}, "body_flattening = 0.6 must be <= 0.5"),
    ({"earth": "sphere", "body_radius": 0.0}, "body_radius = 0.0 must be >= 1.0 m"),
    ({"earth": "sphere", "body_gm": -1.0}, "body_gm = -1.0 must be >= 0.0 m3/s2"),
    ({"body_rotation_rate": float("nan")}, "body_rotation_rate = nan is not finite"),
]


def _flown_alike(run_probe, native_fmu_path, bad) -> list:
    """Each (parameters, expected message) of `bad` flown 3 steps in both FMUs, which must give the
    same statuses, outputs and error messages: (parameters, expected, init status, step statuses,
    error messages) per case."""
    cases = {f"bad{k}": parameters for k, (parameters, _) in enumerate(bad)}
    python = run_probe(_program(cases, steps=3))
    native = run_probe(_program(cases, steps=3), fmu=native_fmu_path)
    python_runs, native_runs = _runs(python, cases), _runs(native, cases)
    flown = []
    for (name, parameters), (_, expected) in zip(cases.items(), bad, strict=True):
        init_p, statuses_p, outputs_p = python_runs[name]
        init_n, statuses_n, outputs_n = native_runs[name]
        assert (init_n, statuses_n) == (init_p, statuses_p), parameters
        np.testing.assert_array_equal(outputs_n, outputs_p)
        errors = _errors(native, name)
        assert errors == _errors(python, name), parameters
        flown.append((parameters, expected, init_n, statuses_n, errors))
    return flown


def test_every_bad_parameter_gives_the_same_statuses_and_messages(run_probe, native_fmu_path):
    for parameters, expected, init, statuses, errors in _flown_alike(run_probe, native_fmu_path, BAD):
        assert (init, statuses) == (FMI_OK, [FMI_DISCARD]), parameters
        assert any(expected in message for message in errors), errors
        assert any("refusing to step at t = 0.0 s" in message for message in errors)


@pytest.mark.parametrize("kind, expected", [
    ("BROKEN", "reference.area_m2: missing"),
    ("HUGE", "coefficients.C_A[0][0]: 1e+300 must be a number within +-10000.0"),
])
def test_bad_databases_are_refused_alike(run_probe, native_fmu_path, tmp_path, kind, expected):
    if kind == "BROKEN":
        native_db = _converted(tmp_path, lambda text: re.sub(r"reference\.area_m2 .*\n", "", text))
    else:
        native_db = _converted(tmp_path, lambda text: re.sub(r"(coefficients\.C_A .*\n)\S+", r"\g<1>1e300", text))
    for fmu, database in ((None, _bad_json(tmp_path, kind)), (native_fmu_path, native_db)):
        report = run_probe(_program({"bad": {"aero_database": str(database)}}, steps=3), fmu=fmu)
        init, statuses, _ = _runs(report, {"bad": None})["bad"]
        assert (init, statuses) == (FMI_OK, [FMI_DISCARD])
        errors = _errors(report, "bad")
        assert any(f"parameter aero_database = '{database}': {database}: {expected}" == e[len("bad: "):]
                   for e in errors), errors


def test_native_fmu_names_a_json_database_and_the_conversion(run_probe, native_fmu_path):
    report = run_probe(_program({"json": {"aero_database": str(DEFAULT_AERO_DATABASE)}}, steps=1),
                       fmu=native_fmu_path)
    assert _runs(report, {"json": None})["json"][1] == [FMI_DISCARD]
    assert any("trajmatch aero convert" in e for e in _errors(report, "json"))


def test_a_converted_database_flies_like_its_json(run_probe, native_fmu_path, tmp_path):
    """A non-default database (2 Kn rows: the straight-line PCHIP case), given to each FMU in its form."""
    database = tmp_path / "analytic.json"
    database.write_text(json.dumps(analytic_database(C_A0=1.5, C_Na=2.2, C_ma=-0.3, C_mq=-0.4,
                                                     C_lp=-0.01, C_l0=1e-4)))
    converted = convert_aero_database(database, tmp_path / "analytic.txt")
    parameters = {**LIGHT, "q0": 0.02, "r0": 0.01}
    python = run_probe(_program({"a": {**parameters, "aero_database": str(database)}}))
    native = run_probe(_program({"a": {**parameters, "aero_database": str(converted)}}), fmu=native_fmu_path)
    (init_p, statuses_p, outputs_p), (init_n, statuses_n, outputs_n) = (
        _runs(python, {"a": None})["a"], _runs(native, {"a": None})["a"])
    assert (init_n, statuses_n) == (init_p, statuses_p) == (FMI_OK, [FMI_OK] * STEPS)
    _assert_twins(outputs_p, outputs_n, python["output_names"])


def test_reset_repeats_and_instances_do_not_interfere(run_probe, native_fmu_path):
    light = {**LIGHT, "q0": 0.02}
    ops = [{"op": "instantiate", "name": "a"}, {"op": "instantiate", "name": "b"},
           {"op": "init", "name": "a", "parameters": light}, {"op": "init", "name": "b", "parameters": {}}]
    for _ in range(100):
        ops += [{"op": "step", "name": "a", "count": 1, "size": STEP},
                {"op": "step", "name": "b", "count": 1, "size": STEP}]
    ops += [{"op": "init", "name": "a", "reset": True, "parameters": light},
            {"op": "step", "name": "a", "count": 100, "size": STEP}]
    report = run_probe(ops, fmu=native_fmu_path)
    rows_a = np.array([r["outputs"][0] for r in report["report"][4:204:2]])
    rows_b = np.array([r["outputs"][0] for r in report["report"][5:204:2]])
    again = np.array(report["report"][-1]["outputs"])
    np.testing.assert_array_equal(again, rows_a)
    alone = run_probe(_program({"b": {}}, steps=100), fmu=native_fmu_path)
    np.testing.assert_array_equal(rows_b, np.array(alone["report"][2]["outputs"]))
    assert not np.array_equal(rows_a, rows_b)


def test_round_earth_observations_at_t0_and_after_reset_match(run_probe, native_fmu_path):
    """The ground track's time is the published state's: 0 after (re-)initialisation."""
    parameters = {"earth": "wgs84", "latitude0": 0.5, "longitude0": -1.0}
    ops = [{"op": "instantiate", "name": "a"}, {"op": "init", "name": "a", "parameters": parameters},
           {"op": "get", "name": "a"}, {"op": "step", "name": "a", "count": 500, "size": STEP},
           {"op": "init", "name": "a", "reset": True, "parameters": parameters}, {"op": "get", "name": "a"},
           {"op": "step", "name": "a", "count": 3, "size": STEP}]
    python, native = run_probe(ops)["report"], run_probe(ops, fmu=native_fmu_path)["report"]
    assert native == python
    start = dict(zip(OUTPUT_NAMES, native[2]["outputs"], strict=True))
    # the start point, to the geodetic conversion's round-off (one ulp of 0.5 here)
    assert (start["latitude"], start["longitude"]) == (pytest.approx(0.5, abs=1e-15), -1.0)
    assert start["altitude"] == pytest.approx(121920.0, abs=1e-6) and native[5] == native[2]


def test_the_propulsion_cases_burn_out_once_and_fly_dry_after(matrix):
    python, native = matrix
    column = {name: OUTPUT_NAMES.index(name) for name in
              ("thrust_applied", "propellant_remaining", "mass", "F_Ax", "F_Ax_aero", "x_cm_now")}
    for case in ("burn_through_burnout", "burn_spinning_thin_steps", "burn_round_earth", "burn_vacuum"):
        outputs = _runs(native, CASES)[case][2]
        burnouts = _infos(native, case)
        assert len(burnouts) == 1 and "propellant burnt out at t = " in burnouts[0], case
        thrust = CASES[case]["thrust"]
        burnout = MOTOR["propellant_mass"] * MOTOR["specific_impulse"] * 9.80665 / thrust
        assert float(burnouts[0].split("at t = ")[1].split(" s")[0]) == pytest.approx(burnout, rel=1e-12)
        times = STEP * np.arange(1, len(outputs) + 1)
        np.testing.assert_array_equal(outputs[:, column["thrust_applied"]], np.where(times < burnout, thrust, 0.0))
        after = times > burnout
        assert after.any() and set(outputs[after, column["propellant_remaining"]]) == {0.0}
        assert set(outputs[after, column["mass"]]) == {CASES[case].get("m", 149.96)}
        np.testing.assert_array_equal(outputs[:, column["F_Ax"]],
                                      outputs[:, column["F_Ax_aero"]] + outputs[:, column["thrust_applied"]])
    merged = _runs(native, CASES)["merged_mass_zero_thrust"][2]   # no thrust: the loaded vehicle, constant
    assert set(merged[:, column["propellant_remaining"]]) == {1.5}
    assert set(merged[:, column["mass"]]) == {LIGHT["m"] + 1.5}
    assert set(merged[:, column["x_cm_now"]]) == {(LIGHT["m"] * LIGHT["x_cm"] - 1.5 * 0.2) / (LIGHT["m"] + 1.5)}
    assert not _infos(native, "merged_mass_zero_thrust")
    assert _runs(native, CASES)["negative_thrust_with_propellant"][1] == [FMI_DISCARD]
    assert any("input thrust = -20.0 N must be >= 0 N for a motor (propellant_mass > 0): it cannot pull" in e
               for e in _errors(native, "negative_thrust_with_propellant"))
    assert _runs(native, CASES)["negative_thrust_without_propellant"][1] == [FMI_OK] * STEPS   # an axial force


def _input_program(name, parameters, thrusts, size):
    """Instantiate, initialise, then per step: set the input thrust, one step (times n size)."""
    ops = [{"op": "instantiate", "name": name}, {"op": "init", "name": name, "parameters": parameters}]
    for n, thrust in enumerate(thrusts):
        ops += [{"op": "set", "name": name, "values": {"thrust": thrust}},
                {"op": "step", "name": name, "count": 1, "size": size, "start": n * size}]
    return ops


INPUT_CASES = {   # {case: (parameters, thrust per step, step size)}
    "held_input": ({**LIGHT, **MOTOR, "q0": 0.01, "r0": 0.01}, [400.0] * 1000, STEP),
    "varying_input": ({**LIGHT, **MOTOR, "r0": 0.01}, [300.0 + 200.0 * math.sin(0.01 * n) for n in range(1000)], STEP),
    # steps of 0.25 s in substeps of 0.01 s: the burn-out inside a substep inside a step, then off
    "coarse_steps_burnout_in_a_substep": ({**LIGHT, **MOTOR, "q0": 0.01}, [400.0] * 36 + [0.0] * 4, 0.25),
    "coarse_steps_one_substep": ({**LIGHT, **MOTOR, "max_step": 1.0}, [400.0] * 40, 0.25),
}


@pytest.fixture(scope="module")
def input_matrix(run_probe, native_fmu_path):
    ops = [op for name, (parameters, thrusts, size) in INPUT_CASES.items()
           for op in _input_program(name, parameters, thrusts, size)]
    return run_probe(ops), run_probe(ops, fmu=native_fmu_path)


def _input_runs(report, name):
    """(step statuses, outputs array) of one case of the input program."""
    steps = [op for op in report["report"] if op["op"] == "step"]
    start = 0
    for other, (_parameters, thrusts, _size) in INPUT_CASES.items():
        if other == name:
            rows = steps[start:start + len(thrusts)]
            return [s for r in rows for s in r["statuses"]], np.array([r["outputs"][0] for r in rows])
        start += len(thrusts)
    raise KeyError(name)


@pytest.mark.parametrize("case", list(INPUT_CASES))
def test_the_thrust_input_set_every_step_flies_like_the_python_fmu(input_matrix, case):
    python, native = input_matrix
    statuses_p, outputs_p = _input_runs(python, case)
    statuses_n, outputs_n = _input_runs(native, case)
    assert statuses_n == statuses_p == [FMI_OK] * len(INPUT_CASES[case][1])
    _assert_twins(outputs_p, outputs_n, OUTPUT_NAMES)
    assert _errors(native, case) == _errors(python, case) == []
    assert _infos(native, case) == _infos(python, case)
    assert len(_infos(native, case)) == 1   # 300 + 200 sin(t) N burns 1.5 kg by 9.7 s


def test_the_held_input_equals_the_thrust_start_value(input_matrix, matrix):
    """Setting thrust = 400 N before every step flies as the start value 400 N does."""
    held = _input_runs(input_matrix[1], "held_input")[1]
    assert INPUT_CASES["held_input"][0] == {k: v for k, v in CASES["burn_through_burnout"].items() if k != "thrust"}
    np.testing.assert_array_equal(held, _runs(matrix[1], CASES)["burn_through_burnout"][2][:len(held)])


def test_every_bad_propulsion_parameter_gives_the_same_statuses_and_messages(run_probe, native_fmu_path):
    bad = BAD_PROPULSION_PARAMETERS + [
        ({"propellant_mass": 1.0, "propellant_station": 5.0, "reference_station": 0.8},   # two at once, "; "
         "parameter specific_impulse = 0.0 must be > 0 s when propellant_mass = 1.0 > 0"),
        ({"propellant_mass": 1.0, "specific_impulse": 200.0, "propellant_station": -0.61},   # the base: inside
         None),
        ({"propellant_mass": 1e-300, "specific_impulse": 200.0, "propellant_station": 0.91}, None),   # the nose
        ({**MOTOR, "m": -1.0}, "parameter m = -1.0 must be >= 1e-06 kg"),   # limits first, then the motor's
    ]
    flown = _flown_alike(run_probe, native_fmu_path, bad)
    for parameters, expected, init, statuses, errors in flown:
        assert (init, statuses) == (FMI_OK, [FMI_DISCARD] if expected else [FMI_OK] * 3), parameters
        if expected:
            assert any(expected in message for message in errors), errors
            assert any("refusing to step at t = 0.0 s" in message for message in errors)
    two_at_once = flown[len(BAD_PROPULSION_PARAMETERS)][-1]
    assert any("propellant_station = 5.0 m is outside the body: it must lie between the base (-0.72" in e
               for e in two_at_once)


# ---- doStep arguments and the substep cap (issue 17, items 6 and 8) ----------------------------

def _twins(run_probe, native_fmu_path, ops):
    return run_probe(ops), run_probe(ops, fmu=native_fmu_path)


BAD_STEP_ARGUMENTS = [   # (currentCommunicationPoint, communicationStepSize, the message's words)
    (math.nan, STEP, "fmi2DoStep: currentCommunicationPoint nan s is not this instance's time 0 s"),
    (math.inf, STEP, "fmi2DoStep: currentCommunicationPoint inf s is not this instance's time 0 s"),
    (-math.inf, STEP, "fmi2DoStep: currentCommunicationPoint -inf s is not this instance's time 0 s"),
    (1e300, STEP, "fmi2DoStep: currentCommunicationPoint 1.0000000000000001e+300 s is not this instance's time 0 s"),
    (0.5, STEP, "fmi2DoStep: currentCommunicationPoint 0.5 s is not this instance's time 0 s (the start time, "
                "or where the last step ended; |t| <= 1e+12 s)"),
    (0.0, math.nan, "fmi2DoStep: communication step size nan s must be > 0 and finite"),
    (0.0, math.inf, "fmi2DoStep: communication step size inf s must be > 0 and finite"),
    (0.0, -STEP, "fmi2DoStep: communication step size -0.01 s must be > 0 and finite"),
    (0.0, 0.0, "fmi2DoStep: communication step size 0 s must be > 0 and finite"),
]


@pytest.mark.parametrize("earth", ["flat", "wgs84"])
def test_bad_step_arguments_are_discarded_alike_and_the_instance_flies_on(run_probe, native_fmu_path, earth):
    """NaN, inf, 1e300 or another time than the instance's (once: native OK with a NaN or 9e279
    longitude), and a non-finite or non-positive step size: fmi2Discard with the same message in
    both twins (the Python FMU's doStep cannot return fmi2Error), outputs unchanged and finite,
    and a correct doStep after it flies as if nothing happened."""
    parameters = {"earth": earth, "latitude0": 0.5, "longitude0": -1.0} if earth == "wgs84" else {}
    ops = []
    for k, (start, size, _) in enumerate(BAD_STEP_ARGUMENTS):
        ops += [{"op": "instantiate", "name": f"s{k}"}, {"op": "init", "name": f"s{k}", "parameters": parameters},
                {"op": "get", "name": f"s{k}"},
                {"op": "step", "name": f"s{k}", "count": 1, "size": size, "start": start},
                {"op": "step", "name": f"s{k}", "count": 3, "size": STEP}]
    python, native = _twins(run_probe, native_fmu_path, ops)
    reference = run_probe(_program({"ref": parameters}, steps=3), fmu=native_fmu_path)["report"][2]["outputs"]
    for k, (_, _, words) in enumerate(BAD_STEP_ARGUMENTS):
        for report in (python, native):
            rows = report["report"][5 * k: 5 * k + 5]
            assert rows[3]["statuses"] == [FMI_DISCARD], words
            assert rows[3]["outputs"][0] == rows[2]["outputs"] and np.all(np.isfinite(rows[3]["outputs"][0]))
            assert rows[4]["statuses"] == [FMI_OK] * 3 and rows[4]["outputs"] == reference
            assert _errors(report, f"s{k}") == [f"s{k}: {words}" + (
                "" if "|t|" in words or "step size" in words else
                " (the start time, or where the last step ended; |t| <= 1e+12 s)")]
        assert python["report"][5 * k: 5 * k + 5] == native["report"][5 * k: 5 * k + 5]


def test_a_step_within_the_time_tolerance_and_after_a_start_time_flies(run_probe, native_fmu_path):
    """The time check allows 1e-9 of the time (at least 1e-9 s), hosts' accumulated round-off;
    fmi2SetupExperiment's start time is where the first step starts (the probe's is 0)."""
    ops = [{"op": "instantiate", "name": "a"}, {"op": "init", "name": "a", "parameters": {}},
           {"op": "step", "name": "a", "count": 1, "size": STEP, "start": 5e-10},
           {"op": "step", "name": "a", "count": 1, "size": STEP, "start": STEP + 3e-9},
           {"op": "step", "name": "a", "count": 1, "size": STEP, "start": STEP + 1e-9}]
    ops += [{"op": "instantiate", "name": "b"}, {"op": "init", "name": "b", "parameters": {}, "start_time": 5.0},
            {"op": "step", "name": "b", "count": 3, "size": STEP},   # the last one starts at 5 + 2 h
            {"op": "step", "name": "b", "count": 1, "size": STEP, "start": 0.0}]
    python, native = _twins(run_probe, native_fmu_path, ops)
    assert [r["statuses"] for r in python["report"][2:5]] == [[FMI_OK], [FMI_DISCARD], [FMI_OK]]
    assert [r["statuses"] for r in python["report"][7:]] == [[FMI_OK] * 3, [FMI_DISCARD]]
    assert python["report"] == native["report"] and _errors(python, "a") == _errors(native, "a")
    assert _errors(python, "b") == _errors(native, "b") == [
        f"b: fmi2DoStep: currentCommunicationPoint 0 s is not this instance's time {(5.0 + 2 * STEP) + STEP:.17g} "
        "s (the start time, or where the last step ended; |t| <= 1e+12 s)"]


def test_a_step_over_the_substep_cap_is_discarded_at_once(run_probe, native_fmu_path):
    """max_step 1e-6 s and a 1000 s step need 1e9 substeps (minutes, before the cap): refused
    before integrating, in both twins, within a second; shorter steps then fly. (The cap's
    boundary: tests/rv6dof/test_integrator_cap.py.)"""
    ops = [{"op": "instantiate", "name": "a"}, {"op": "init", "name": "a", "parameters": {"max_step": 1e-6}},
           {"op": "step", "name": "a", "count": 1, "size": 1000.0, "timed": True},
           {"op": "step", "name": "a", "count": 1, "size": 0.1 + 1e-6, "timed": True},
           {"op": "step", "name": "a", "count": 2, "size": STEP}]
    python, native = _twins(run_probe, native_fmu_path, ops)
    for report in (python, native):
        over, beyond, after = report["report"][2:]
        assert over["statuses"] == [FMI_DISCARD] and over["seconds"] < 1.0
        assert beyond["statuses"] == [FMI_DISCARD] and beyond["seconds"] < 1.0
        assert after["statuses"] == [FMI_OK, FMI_OK]
        assert _errors(report, "a") == [
            f"a: fmi2DoStep: communication step size {size!r} s needs more than 100000 substeps of max_step = "
            "1e-06 s (the cap per doStep): not integrated; take shorter communication steps"
            for size in (1000.0, 0.1 + 1e-6)]
    strip = [{k: v for k, v in r.items() if k != "seconds"} for r in python["report"]]
    assert strip == [{k: v for k, v in r.items() if k != "seconds"} for r in native["report"]]
    at_cap = run_probe([{"op": "instantiate", "name": "a"},   # 1 s in 1e-5 s: 100,000 substeps, allowed
                        {"op": "init", "name": "a", "parameters": {"max_step": 1e-5}},
                        {"op": "step", "name": "a", "count": 1, "size": 1.0}], fmu=native_fmu_path)
    assert at_cap["report"][2]["statuses"] == [FMI_OK]


# ---- table files: regular files within 64 MiB only (issue 17, items 5 and 14) --------------------

def _probe_within(ops, fmu, seconds):
    """The probe on one FMU, killed after `seconds`: a hang fails the test, never the runner."""
    program = json.dumps({"fmu": str(fmu), "ops": ops})
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    try:
        done = subprocess.run([sys.executable, str(PROBE)], input=program, capture_output=True, text=True,
                              timeout=seconds, env=env, cwd=str(PROBE.parents[1]))
    except subprocess.TimeoutExpired:
        pytest.fail(f"the FMU hung for {seconds} s")
    assert done.returncode == 0, done.stderr[-3000:]
    return json.loads(done.stdout)


def _special_files(folder):
    """{case: (path, the refusal's words)}: a FIFO, a device, a sparse file over the limit, a folder."""
    fifo = folder / "database.fifo"
    os.mkfifo(fifo)
    sparse = folder / "sparse.txt"
    with open(sparse, "wb"):
        pass
    os.truncate(sparse, 64 * 1024 * 1024 + 1)   # no disk used: a hole
    (folder / "a_folder").mkdir()
    return {"fifo": (fifo, "is not a regular file (a FIFO, device or socket)"),
            "dev_zero": (Path("/dev/zero"), "is not a regular file (a FIFO, device or socket)"),
            "over_the_limit": (sparse, "is 67108865 bytes, more than the limit of 67108864 bytes (64 MiB)"),
            "directory": (folder / "a_folder", "is a directory, not a regular file")}


def test_table_files_must_be_regular_and_within_the_limit(native_fmu_path, fmu_path, tmp_path):
    """Once: a FIFO blocked exitInitializationMode forever (both), /dev/zero read until memory ran
    out (Python), a 3 GB sparse file was read whole (native), a folder gave "out of memory
    reading 9223372036854775807 bytes" (native). Now each is refused by its status, before
    it is opened or read, with the same message in both twins."""
    cases = _special_files(tmp_path)
    ops = []
    for name, (path, _) in cases.items():
        ops += [{"op": "instantiate", "name": name},
                {"op": "init", "name": name, "parameters": {"aero_database": str(path)}},
                {"op": "step", "name": name, "count": 1, "size": STEP}]
    python, native = _probe_within(ops, fmu_path, 120), _probe_within(ops, native_fmu_path, 60)
    for name, (path, words) in cases.items():
        for report in (python, native):
            init, statuses, _ = _runs(report, cases)[name]
            assert (init, statuses) == (FMI_OK, [FMI_DISCARD]), name
            assert _errors(report, name)[0] == f"{name}: parameter aero_database = '{path}': {path}: {words}"
        assert _errors(python, name) == _errors(native, name)


# ---- refused setReal/getReal, and finite outputs on edge parameters (items 4, 9, 10) -------------

def test_setting_a_fixed_parameter_an_output_or_after_terminate_is_refused_alike(run_probe, native_fmu_path):
    """Once the Python FMU accepted all three silently. Both refuse each in the same words and
    keep the value; the native FMU returns fmi2Error, the Python one fmi2OK, as pythonfmu 0.7
    has no fmi2Error for a setter (any exception of the slave is fmi2Fatal)."""
    m, thrust, altitude, gravity = (VALUE_REFERENCES[n] for n in ("m", "thrust", "altitude",
                                                                   "inverse_square_gravity"))
    ops = [{"op": "instantiate", "name": "a"}, {"op": "init", "name": "a", "parameters": {}},
           {"op": "real", "name": "a", "vrs": [thrust, m], "values": [10.0, 99.0]},     # the input, then m
           {"op": "real", "name": "a", "vrs": [altitude], "values": [5.0]},
           {"op": "set", "name": "a", "values": {"inverse_square_gravity": False, "earth": "wgs84"}},
           {"op": "real", "name": "a", "vrs": [m, thrust, altitude]},
           {"op": "step", "name": "a", "count": 1, "size": STEP},
           {"op": "terminate", "name": "a"},
           {"op": "real", "name": "a", "vrs": [thrust], "values": [20.0]},
           {"op": "real", "name": "a", "vrs": [m, thrust]}]
    python, native = _twins(run_probe, native_fmu_path, ops)
    expected = [
        f"a: value reference {m}: m is a fixed parameter, set only before initialization ends",
        f"a: value reference {altitude}: altitude is an output and cannot be set",
        f"a: value reference {gravity}: inverse_square_gravity is a fixed parameter, set only before "
        "initialization ends",
        f"a: value reference {VALUE_REFERENCES['earth']}: earth is a fixed parameter, set only before "
        "initialization ends",
        "fmi2SetReal: not allowed in terminated"]
    assert _errors(python, "a") == _errors(native, "a") == expected
    for report, refused in ((python, FMI_OK), (native, FMI_ERROR)):
        rows = report["report"]
        assert [rows[2]["status"], rows[3]["status"], rows[4]["statuses"], rows[8]["status"]] == [
            refused, refused, [refused, refused], refused]
        assert rows[5]["values"][:2] == [149.96, 10.0]        # m kept, the input taken
        assert rows[6]["statuses"] == [FMI_OK] and rows[7]["status"] == FMI_OK
        assert rows[9]["values"] == [149.96, 10.0]            # nothing set after terminate
    assert python["report"][5] == native["report"][5] and python["report"][6] == native["report"][6]


def test_an_unknown_value_reference_is_named_never_fatal(run_probe, native_fmu_path):
    """getReal of value reference 9999: once Fatal ('list index out of range') in the Python
    FMU; now logged as in the native FMU (fmi2Error there; fmi2OK with NaN in its place in
    the Python one, which cannot return fmi2Error), and the instance flies on."""
    ops = [{"op": "instantiate", "name": "a"}, {"op": "init", "name": "a", "parameters": {}},
           {"op": "real", "name": "a", "vrs": [9999]},
           {"op": "real", "name": "a", "vrs": [0, 9999]},
           {"op": "real", "name": "a", "vrs": [9999], "values": [1.0]},
           {"op": "step", "name": "a", "count": 2, "size": STEP}]
    python, native = _twins(run_probe, native_fmu_path, ops)
    words = "a: value reference 9999 is not a Real variable"
    assert _errors(python, "a") == _errors(native, "a") == [words] * 3
    assert [r["status"] for r in native["report"][2:5]] == [FMI_ERROR] * 3
    assert [r["status"] for r in python["report"][2:5]] == [FMI_OK] * 3
    assert math.isnan(python["report"][2]["values"][0]) and python["report"][3]["values"][0] == 149.96
    assert python["report"][5] == native["report"][5] and native["report"][5]["statuses"] == [FMI_OK] * 2


EDGE_PARAMETERS = {   # vacuum, a denormal density (once Fatal in the Python FMU: 'math domain error')
    "vacuum": {"density_scale": 0.0, "q0": 0.01},
    "denormal_density": {"density_scale": 5e-324, "q0": 0.01},
    "denormal_density_wgs84": {"density_scale": 5e-324, "earth": "wgs84", "latitude0": 0.5},
    "smallest_normal_force": {"C_N_scale": 1e-6, "q0": 0.01},
}


def test_edge_parameters_fly_with_every_output_finite_alike(run_probe, native_fmu_path):
    """Vacuum and a denormal density_scale are free-molecular flight: Kn is reported at its cap
    1e300 (once +inf), the loads vanish, every one of the 34 outputs is finite and the twins
    agree bit for bit. C_N_scale 0 (no normal force: x_cp and the static margin at infinity,
    once NaN) is refused by its limit, 1e-6 (tests/fmu/bad_parameters.py)."""
    ops = []
    for name, parameters in EDGE_PARAMETERS.items():
        ops += [{"op": "instantiate", "name": name}, {"op": "init", "name": name, "parameters": parameters},
                {"op": "get", "name": name}, {"op": "step", "name": name, "count": 200, "size": STEP}]
    python, native = _twins(run_probe, native_fmu_path, ops)
    assert python["report"] == native["report"]
    knudsen = OUTPUT_NAMES.index("knudsen")
    for k, name in enumerate(EDGE_PARAMETERS):
        init, first, steps = python["report"][4 * k + 1: 4 * k + 4]
        assert init["status"] == FMI_OK and steps["statuses"] == [FMI_OK] * 200, name
        outputs = np.array([first["outputs"]] + steps["outputs"])
        assert np.all(np.isfinite(outputs)), [OUTPUT_NAMES[i] for i in np.where(~np.isfinite(outputs))[1]]
        if "density" in name or name == "vacuum":
            assert set(outputs[:, knudsen]) == {1e300} and set(outputs[:, OUTPUT_NAMES.index("qbar")]) <= {0.0, 5e-324}
        assert _errors(python, name) == _errors(native, name) == []


MARS_ATMOSPHERE = DEFAULT_AERO_DATABASE.parents[1] / "atmosphere" / "mars_glenn.csv"


def test_a_tabulated_atmosphere_flies_alike(run_probe, native_fmu_path, tmp_path):
    """The `atmosphere` parameter: the Mars table as CSV (Python) and converted (native), over Mars,
    from 60 km: bit for bit; and it is not the US 1976 flight."""
    converted = convert_atmosphere_table(MARS_ATMOSPHERE, tmp_path / "mars.txt")
    mars = {**LIGHT, "earth": "mars", "h0": 6.0e4, "u0": 4000.0, "w0": 500.0, "theta0": -0.2, "q0": 0.01}
    cases = {"mars_air": {**mars, "atmosphere": str(MARS_ATMOSPHERE)}}
    python = _runs(run_probe(_program(cases, steps=800)), cases)["mars_air"]
    cases_native = {"mars_air": {**mars, "atmosphere": str(converted)}, "earth_air": mars}
    native = _runs(run_probe(_program(cases_native, steps=800), fmu=native_fmu_path), cases_native)
    assert python[:2] == native["mars_air"][:2] == (FMI_OK, [FMI_OK] * 800)
    _assert_twins(python[2], native["mars_air"][2], OUTPUT_NAMES)
    mach = OUTPUT_NAMES.index("mach")
    assert not np.array_equal(native["mars_air"][2][:, mach], native["earth_air"][2][:, mach])


def test_a_missing_atmosphere_file_is_refused_alike(run_probe, native_fmu_path, tmp_path):
    missing = str(tmp_path / "no_such_air.csv")
    cases = {"bad": {"atmosphere": missing}}
    for fmu in (None, native_fmu_path):
        report = run_probe(_program(cases, steps=2), fmu=fmu)
        assert _runs(report, cases)["bad"][:2] == (FMI_OK, [FMI_DISCARD])
        assert f"bad: parameter atmosphere = '{missing}': file {missing} not found" in _errors(report, "bad")
