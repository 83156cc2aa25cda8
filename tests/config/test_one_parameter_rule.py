"""One parameter rule (issue "one problem, one path", item 5): a Real parameter of the vehicle FMU
is set the same way in a vehicle file (vehicle.parameters), in a scenario's
components.<name>.parameters, by --set, by --result and in the API's design: the same names
(orchestrator.config.design.design_name_problem), each value within the FMU's own limits
(rv6dof.interface.limit_problem) with the same reason, and the same flight to the bit.

The parameters the scenario's own sections set for every vehicle (initial_state, environment,
experiment.max_step_s: orchestrator.config.fmu_parameters.SHARED_KEYS) are composed after a
component's values (Scenario.fmu_parameters), so a vehicle's parameters refuse them, naming the
key that sets them; a design, composed last, may hold them.
"""

import json
import re
from pathlib import Path

import pytest

import trajmatch
from orchestrator.cli import main
from orchestrator.config.design import design_name_problem
from orchestrator.config.fmu_parameters import SHARED_KEYS
from orchestrator.config.scenario import load_scenario
from rv6dof import interface
from tests.conftest import ROOT

LIMITS = {v.name: v for v in interface.REAL_PARAMETERS}
CANDIDATE_VEHICLE = re.compile(r"^(    vehicle: )(.*lightweight\.yaml)$", re.M)


def _write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


def with_vehicle_parameter(scenario_file: Path, folder: Path, name: str, value) -> Path:
    """The test scenario whose candidate's vehicle file also gives `name: value` (or gives it instead)."""
    text = scenario_file.read_text()
    source = Path(CANDIDATE_VEHICLE.search(text).group(2)).read_text()
    given = re.compile(rf"^    {re.escape(name)}: .*$", re.M)
    vehicle_text, count = given.subn(f"    {name}: {value}", source) if given.search(source) else \
        re.subn(r"^(  parameters:)$", rf"\1\n    {name}: {value}", source, count=1, flags=re.M)
    assert count == 1
    vehicle = _write(folder / "odd_vehicle.yaml", vehicle_text)
    return _write(folder / "vehicle_file.yaml", CANDIDATE_VEHICLE.sub(rf"\g<1>{vehicle}", text, count=1))


def with_component_parameter(scenario_file: Path, folder: Path, name: str, value) -> Path:
    """The test scenario with `components.candidate.parameters: {name: value}`."""
    text, count = CANDIDATE_VEHICLE.subn(rf"\g<0>\n    parameters: {{{name}: {value}}}",
                                         scenario_file.read_text(), count=1)
    assert count
    return _write(folder / "component.yaml", text)


def with_free_bounds(scenario_file: Path, folder: Path, name: str, lower, upper) -> Path:
    """The test scenario with `name` free within [lower, upper]."""
    text = scenario_file.read_text().replace("  free: [m, x_cm, Ixx, I]", f"  free: [m, x_cm, Ixx, I, {name}]")
    text = text.replace("    I: [3.0, 6.234375]", f"    I: [3.0, 6.234375]\n    {name}: [{lower}, {upper}]")
    return _write(folder / "bounds.yaml", text)


def result_file(scenario_file: Path, folder: Path, name: str, value) -> Path:
    """A result.json holding the candidate's own design and `name: value`."""
    design = load_scenario(scenario_file).design("candidate")
    return _write(folder / "result.json", json.dumps({"parameters": {**design, name: value}}))


def cli(argv: list, capsys) -> tuple[int, str, dict | None]:
    """(exit code, stderr, result.json or None) of `trajmatch simulate ... -o argv's out`."""
    code = main(argv)
    out = Path(argv[argv.index("-o") + 1])
    result = json.loads((out / "result.json").read_text()) if (out / "result.json").is_file() else None
    return code, capsys.readouterr().err, result


# (a) the same flight from every entry

@pytest.mark.parametrize("name, value", [("C_A_scale", 1.1), ("C_N_scale", 0.9)])
def test_a_real_parameter_set_in_any_entry_flies_the_same(scenario_file, tmp_path, capsys, name, value):
    baseline = trajmatch.simulate(scenario_file)
    vehicle_file = with_vehicle_parameter(scenario_file, tmp_path, name, value)
    component = with_component_parameter(scenario_file, tmp_path, name, value)
    assert load_scenario(vehicle_file).components["candidate"].parameters[name] == value
    assert load_scenario(component).components["candidate"].parameters[name] == value
    flights = {
        "vehicle.parameters": trajmatch.simulate(vehicle_file).J,
        "components.candidate.parameters": trajmatch.simulate(component).J,
        "API design": trajmatch.simulate(scenario_file, {name: value}).J,
    }
    code, err, result = cli(["simulate", str(scenario_file), "--set", f"{name}={value}",
                             "-o", str(tmp_path / "set")], capsys)
    assert code == 0, err
    flights["--set"] = result["J"]
    assert result["design"][name] == value
    result_path = result_file(scenario_file, tmp_path, name, value)
    code, err, result = cli(["simulate", str(scenario_file), "--result", str(result_path),
                             "-o", str(tmp_path / "result")], capsys)
    assert code == 0, err
    flights["--result"] = result["J"]
    assert baseline.ok and all(J != baseline.J for J in flights.values()), (baseline.J, flights)
    assert len(set(flights.values())) == 1, flights         # the same J to the bit


# (b) the same bad value: exit 2 with the FMU's reason from every entry

BAD_VALUES = [("C_A_scale", -1.0), ("C_N_scale", 0.0), ("reference_station", 2000.0)]


@pytest.mark.parametrize("name, value", BAD_VALUES)
def test_a_value_outside_the_fmu_limits_is_bad_input_with_one_reason_everywhere(scenario_file, tmp_path,
                                                                                capsys, name, value):
    reason = interface.limit_problem(LIMITS[name], value)
    assert reason
    expected = {
        "vehicle.parameters": (["similarity", str(with_vehicle_parameter(scenario_file, tmp_path, name, value))],
                               f"vehicle_file.yaml: components.candidate.vehicle: odd_vehicle.yaml: "
                               f"vehicle.parameters.{name}: {reason}"),
        "components": (["similarity", str(with_component_parameter(scenario_file, tmp_path, name, value))],
                       f"component.yaml: components.candidate.parameters.{name}: {reason}"),
        "--set": (["simulate", str(scenario_file), "--set", f"{name}={value}", "-o", str(tmp_path / "set")],
                  f"command line: design {name}: {reason}"),
    }
    result = result_file(scenario_file, tmp_path, name, value)
    expected["--result"] = (["simulate", str(scenario_file), "--result", str(result), "-o", str(tmp_path / "result")],
                            f"{result}: parameters.{name}: {reason}")
    expected["robustness --result"] = (["robustness", str(scenario_file), "--result", str(result), "--samples", "2",
                                        "-o", str(tmp_path / "robustness")], f"{result}: parameters.{name}: {reason}")
    for entry, (argv, words) in expected.items():
        assert main(argv) == 2, entry
        err = capsys.readouterr().err
        assert words in err.splitlines(), (entry, err)
        assert "Traceback" not in err
    assert not any((tmp_path / out).exists() for out in ("set", "result", "robustness"))
    with pytest.raises(trajmatch.InputError) as raised:
        trajmatch.simulate(scenario_file, {name: value})
    assert raised.value.problems == (f"design {name}: {reason}",)


def test_a_free_parameter_bound_outside_the_limits_gives_the_same_reason(scenario_file, tmp_path, capsys):
    reason = interface.limit_problem(LIMITS["C_A_scale"], -1.0)
    assert main(["similarity", str(with_free_bounds(scenario_file, tmp_path, "C_A_scale", -1.0, 1.2))]) == 2
    assert (f"bounds.yaml: optimization.bounds.C_A_scale: lower -1.0 is outside the FMU's limits: {reason}"
            in capsys.readouterr().err.splitlines())


# (c) a name that is not a Real parameter: one reason everywhere

@pytest.mark.parametrize("name", ["C_Y_scale", "altitude", "C_A_scale@flight"])
def test_a_name_that_is_no_real_parameter_is_refused_with_one_reason_everywhere(scenario_file, tmp_path,
                                                                                capsys, name):
    reason = design_name_problem(name)
    assert reason
    expected = {
        "vehicle.parameters": (["similarity", str(with_vehicle_parameter(scenario_file, tmp_path, name, 1.0))],
                               f"vehicle_file.yaml: components.candidate.vehicle: odd_vehicle.yaml: "
                               f"vehicle.parameters.{name}: {reason}"),
        "components": (["similarity", str(with_component_parameter(scenario_file, tmp_path, name, 1.0))],
                       f"component.yaml: components.candidate.parameters.{name}: {reason}"),
        "--set": (["simulate", str(scenario_file), "--set", f"{name}=1.0", "-o", str(tmp_path / "set")],
                  f"command line: --set {name}=1.0: {reason}"),
    }
    result = result_file(scenario_file, tmp_path, name, 1.0)
    expected["--result"] = (["simulate", str(scenario_file), "--result", str(result), "-o", str(tmp_path / "r")],
                            f"{result}: parameters.{name}: {reason}")
    for entry, (argv, words) in expected.items():
        assert main(argv) == 2, entry
        err = capsys.readouterr().err
        assert words in err.splitlines(), (entry, err)
    with pytest.raises(trajmatch.InputError) as raised:
        trajmatch.simulate(scenario_file, {name: 1.0})
    assert raised.value.problems == (f"design {name}: {reason}",)


def test_a_string_parameter_is_a_path_in_a_vehicle_and_no_design_value(scenario_file, tmp_path):
    """aero_database stays a vehicle's: a path from its file's folder; a design holds Real values only."""
    (tmp_path / "aero").mkdir()
    database = tmp_path / "aero" / "db.json"
    database.write_bytes((ROOT / "models" / "aero" / "example_sphere_cone.json").read_bytes())
    scenario = load_scenario(with_vehicle_parameter(scenario_file, tmp_path, "aero_database", "aero/db.json"))
    assert scenario.components["candidate"].parameters["aero_database"] == str(database)
    assert design_name_problem("aero_database")


# (d) a parameter the scenario's sections set for every vehicle

SHARED = [("u0", 7000.0, "initial_state.speed_m_s"), ("h0", 1000.0, "initial_state.altitude_ft"),
          ("q0", 0.01, "initial_state.q_rad_s"), ("density_scale", 1.0, "environment.density_scale"),
          ("g0", 9.8, "environment.g0"), ("body_radius", 6.4e6, "environment.body"),
          ("max_step", 0.01, "experiment.max_step_s"), ("atmosphere", "us1976.csv", "environment.atmosphere")]


@pytest.mark.parametrize("name, value, key", SHARED)
def test_a_vehicle_refuses_what_the_scenario_sets_for_every_vehicle_naming_its_key(scenario_file, tmp_path,
                                                                                   capsys, name, value, key):
    found = []
    for path, where in ((with_vehicle_parameter(scenario_file, tmp_path, name, value),
                         "vehicle_file.yaml: components.candidate.vehicle: odd_vehicle.yaml: vehicle.parameters."),
                        (with_component_parameter(scenario_file, tmp_path, name, value),
                         "component.yaml: components.candidate.parameters.")):
        assert main(["similarity", str(path)]) == 2
        lines = [line for line in capsys.readouterr().err.splitlines() if line.startswith(f"{where}{name}: ")]
        assert len(lines) == 1, lines
        found.append(lines[0].removeprefix(f"{where}{name}: "))
    assert found[0] == found[1] and key in found[0], found


def test_a_design_may_hold_a_shared_parameter_composed_last(scenario_file):
    """--set, --result and the API take any Real parameter: a design is applied after the initial state
    and the environment (Scenario.fmu_parameters), so nothing overrides it."""
    scenario = load_scenario(scenario_file)
    assert design_name_problem("q0") is None and design_name_problem("density_scale") is None
    values = scenario.fmu_parameters("candidate", {"q0": 0.03, "density_scale": 0.9})
    assert (values["q0"], values["density_scale"]) == (0.03, 0.9)


@pytest.mark.parametrize("body", ["earth: flat", "body: {shape: ellipsoid, radius_m: 3.3962e6, flattening: 5.9e-3, "
                                  "gm_m3_s2: 4.28e13, j2: 1.96e-3, rotation_rate_rad_s: 7.09e-5}"])
def test_shared_keys_name_every_parameter_the_scenario_sets_over_its_components(scenario_file, tmp_path, body):
    """What Scenario.fmu_parameters sets after a vehicle component's own values is exactly what
    SHARED_KEYS lists: a name it misses would be a component value silently overridden."""
    text = scenario_file.read_text().replace("  g0: 9.80665", f"  g0: 9.80665\n  {body}")
    scenario = load_scenario(_write(tmp_path / "body.yaml", text))
    for name, component in scenario.components.items():
        composed = set(scenario.fmu_parameters(name)) - set(component.parameters)
        assert composed <= set(SHARED_KEYS), composed - set(SHARED_KEYS)
    vehicle = {v.name for v in interface.REAL_PARAMETERS} - set(SHARED_KEYS)
    assert vehicle == {"m", "x_cm", "Ixx", "I", "reference_station", "C_A_scale", "C_N_scale", "C_m_scale",
                       "propellant_mass", "specific_impulse", "propellant_station", "propellant_kxx",
                       "propellant_k"}
