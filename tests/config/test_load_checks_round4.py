"""Reliability round 4: problems refused when a scenario or a --result file is read (exit 2
naming the file, the key and the value) instead of a wrong fit or a failed flight: a free
parameter listed twice (19), a per-experiment key's full path (27), bounds outside the FMU's
limits (28), a --result name that is no FMU parameter (29), a table file the FMU cannot read (31)."""

import json
import os
import re
from pathlib import Path

import pytest

from orchestrator.cli import main
from orchestrator.config.design import parse_design_assignments, read_result_design
from orchestrator.config.scenario import load_scenario
from orchestrator.errors import InputError

ROOT = Path(__file__).resolve().parents[2]
SCENARIOS = ROOT / "models" / "scenarios"
TEL, EX, THREE = (SCENARIOS / f"{n}.yaml" for n in ("telemetry", "example", "three_entries"))
PYTHON_FMU = ROOT / "build" / "RV6DOF.fmu"       # read for its variables only: nothing here is flown
PASSWD_LINE = "root:x:0:0:root:/root:/bin/bash"
M_BOUND = r"^    m: \[[^\]]*\]"


def copy(source: Path, folder: Path, *replacements, as_shipped: bool = False) -> Path:
    """A shipped scenario with absolute paths, the Python FMU, and (pattern, replacement) regex
    substitutions applied (each must match); m's bounds inside the FMU's limits ([1e-6, 14.996]
    for [0.0, 14.996]) unless as_shipped."""
    text = source.read_text()
    text = re.sub(r"^  fmu: .*$", f"  fmu: {PYTHON_FMU}", text, count=1, flags=re.M)
    text = text.replace("../vehicles/", f"{ROOT / 'models' / 'vehicles'}/")
    text = text.replace("../telemetry/", f"{ROOT / 'models' / 'telemetry'}/")
    if not as_shipped:
        text = text.replace("    m: [0.0, 14.996]", "    m: [1.0e-6, 14.996]")
    for pattern, replacement in replacements:
        text, count = re.subn(pattern, replacement, text, flags=re.M)
        assert count, pattern
    path = folder / source.name
    path.write_text(text)
    return path


def problems(path: Path) -> list[str]:
    with pytest.raises(InputError) as raised:
        load_scenario(path)
    return list(raised.value.problems)


# 19: a free parameter listed twice

@pytest.mark.parametrize("free, index, name", [
    ("m, x_cm, Ixx, I, C_A_scale, C_A_scale", 5, "C_A_scale"),
    ("m, x_cm, m, Ixx, I, C_A_scale", 2, "m")])
def test_a_free_parameter_listed_twice_is_refused_at_load(tmp_path, capsys, free, index, name):
    path = copy(TEL, tmp_path, (r"^  free: \[.*\]$", f"  free: [{free}]"))
    first = free.split(", ").index(name)
    expected = f"optimization.free[{index}]: {name!r} given twice (also optimization.free[{first}])"
    assert any(p.startswith(expected) for p in problems(path))
    assert main(["optimize", str(path), "-o", str(tmp_path / "out"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert f"telemetry.yaml: {expected}" in err and "Traceback" not in err
    assert not (tmp_path / "out").exists()


def test_a_per_experiment_parameter_listed_twice_is_refused_at_load(tmp_path):
    path = copy(THREE, tmp_path, (r"^  method: least_squares$",
                                  "  per_experiment: [C_A_scale, x_cm, C_A_scale]\n  method: least_squares"))
    assert any(p.startswith("optimization.per_experiment[2]: 'C_A_scale' given twice "
                            "(also optimization.per_experiment[0])") for p in problems(path))


# 27: a per-experiment section's problems at their full key path

@pytest.mark.parametrize("override, expected", [
    ("initial_state: {flight_path_angle_deg: -25.0, bogus: 1}", "experiments[1].initial_state.bogus: unknown key"),
    ("initial_state: {flight_path_angle_deg: -25.0, speed_m_s: -3}",
     "experiments[1].initial_state.speed_m_s: -3 must be > 0"),
    ("environment: {g0: -1}", "experiments[1].environment.g0: -1 must be >= 0"),
    ("environment: {bogus: 1}", "experiments[1].environment.bogus: unknown key"),
    ("environment: {body: {shape: sphere, radius_m: -5, gm_m3_s2: 4.0e14}}",
     "experiments[1].environment.body.radius_m: -5 must be >= 1.0"),
    ("environment: {atmosphere: no_such_table.csv}", "experiments[1].environment.atmosphere: 'no_such_table.csv'"),
])
def test_a_per_experiment_problem_names_the_experiment(tmp_path, capsys, override, expected):
    path = copy(THREE, tmp_path, (r"^    initial_state: \{flight_path_angle_deg: -25.0\}$", f"    {override}"))
    found = problems(path)
    assert any(p.startswith(expected) for p in found), found
    assert not any(re.match(r"(initial_state|environment)\.", p) for p in found), found
    assert main(["optimize", str(path), "-o", str(tmp_path / "out"), "--quiet"]) == 2
    assert f"three_entries.yaml: {expected}" in capsys.readouterr().err


def test_a_problem_of_the_top_level_section_is_reported_once_not_per_experiment(tmp_path):
    path = copy(THREE, tmp_path, (r"^  r_rad_s: 0.01$", "  r_rad_s: 0.01\n  bogus: 1"))
    found = problems(path)
    assert [p for p in found if "bogus" in p] == [p for p in found if p.startswith("initial_state.bogus: ")]
    assert len([p for p in found if "bogus" in p]) == 1


def test_a_start_the_fmu_refuses_in_one_experiment_is_refused_at_load_naming_it(tmp_path):
    path = copy(THREE, tmp_path, (r"^    initial_state: \{flight_path_angle_deg: -25.0\}$",
                                  "    initial_state: {flight_path_angle_deg: -25.0, speed_m_s: 1.0e300}"))
    found = problems(path)
    assert any(p.startswith("experiments[1].initial_state.speed_m_s: u0 = ") and "must be <= 100000.0 m/s" in p
               for p in found), found


# 28: bounds outside the FMU's limits

@pytest.mark.parametrize("name, bounds, expected", [
    ("m", "[0.0, 14.996]", ["lower 0.0 is outside the FMU's limits: m = 0.0 must be >= 1e-06 kg"]),
    ("body_gm", "[1e300, 1.7e308]",
     ["lower 1e+300 is outside the FMU's limits: body_gm = 1e+300 must be <= 1e+21 m3/s2",
      "upper 1.7e+308 is outside the FMU's limits: body_gm = 1.7e+308 must be <= 1e+21 m3/s2"]),
    ("max_step", "[0.0, 100.0]", ["lower 0.0 is outside the FMU's limits: max_step = 0.0 must be >= 1e-06 s",
                                  "upper 100.0 is outside the FMU's limits: max_step = 100.0 must be <= 10.0 s"]),
    ("body_flattening", "[0.1, 0.9]",
     ["upper 0.9 is outside the FMU's limits: body_flattening = 0.9 must be <= 0.5 1"]),
])
def test_bounds_outside_the_fmu_limits_are_refused_at_load(tmp_path, capsys, name, bounds, expected):
    replacements = [(M_BOUND, f"    m: {bounds}")] if name == "m" else [
        (r"^  free: \[(.*)\]$", rf"  free: [\1, {name}]"), (r"^    C_A_scale: \[0.8, 1.2\]$",
                                                           f"    C_A_scale: [0.8, 1.2]\n    {name}: {bounds}")]
    path = copy(TEL, tmp_path, *replacements)
    found = problems(path)
    for reason in expected:
        assert f"optimization.bounds.{name}: {reason}" in found, found
    assert main(["optimize", str(path), "-o", str(tmp_path / "out"), "--quiet"]) == 2
    assert f"telemetry.yaml: optimization.bounds.{name}: {expected[0]}" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_a_per_experiment_bound_outside_the_limits_is_reported_once_at_its_parameter(tmp_path):
    path = copy(THREE, tmp_path, (M_BOUND, "    m: [0.0, 14.996]"),
                (r"^  method: least_squares$", "  per_experiment: [m]\n  method: least_squares"))
    found = [p for p in problems(path) if p.startswith("optimization.bounds.")]
    assert found == ["optimization.bounds.m: lower 0.0 is outside the FMU's limits: m = 0.0 must be >= 1e-06 kg"]


def test_the_shipped_telemetry_bounds_are_inside_the_fmu_limits(tmp_path):
    assert load_scenario(copy(TEL, tmp_path, as_shipped=True)).optimization.bounds["m"] == (1e-6, 14.996)


# 29: a --result name that is no FMU parameter

def _result(tmp_path: Path, **extra) -> Path:
    path = tmp_path / "result.json"
    path.write_text(json.dumps({"parameters": {"m": 10.0, "x_cm": -0.05, "Ixx": 0.62, "I": 5.2, **extra}}))
    return path


def test_a_result_with_a_per_experiment_parameter_is_refused_before_flying(tmp_path, capsys):
    result = _result(tmp_path, **{"C_A_scale@flight": 1.1})
    out = tmp_path / "out"
    assert main(["simulate", str(copy(EX, tmp_path)), "--result", str(result), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert f"{result}: parameters.C_A_scale@flight: 'C_A_scale@flight' is the value of C_A_scale in experiment " \
           "'flight'" in err
    assert "Traceback" not in err and not out.exists()


@pytest.mark.parametrize("name", ["mass", "altitude", "aero_database_x", "m@"])
def test_a_result_name_that_is_no_real_parameter_of_the_fmu_is_refused(tmp_path, name):
    with pytest.raises(InputError, match=re.escape(f"parameters.{name}: ")):
        read_result_design(_result(tmp_path, **{name: 1.0}))


def test_a_result_and_set_accept_the_same_names(tmp_path):
    assert read_result_design(_result(tmp_path, C_A_scale=1.1))["C_A_scale"] == 1.1
    assert parse_design_assignments(["C_A_scale=1.1"], "--set") == {"C_A_scale": 1.1}
    with pytest.raises(InputError) as raised:
        parse_design_assignments(["C_A_scale@flight=1.1"], "--set")
    with pytest.raises(InputError) as from_file:
        read_result_design(_result(tmp_path, **{"C_A_scale@flight": 1.1}))
    assert raised.value.problems[0].split(": ", 1)[1] == from_file.value.problems[0].split(": ", 1)[1]


# 31: a table file the FMU cannot read, refused at load without quoting it

def _passwd(tmp_path: Path) -> Path:
    path = tmp_path / "passwd"
    path.write_text(f"{PASSWD_LINE}\ndaemon:x:1:1:daemon:/usr/sbin:/usr/sbin/nologin\n")
    return path


def _database(tmp_path: Path, data: dict) -> Path:
    path = tmp_path / "database.json"
    path.write_text(json.dumps(data))
    return path


def _with_database(tmp_path: Path, value: str) -> Path:
    return copy(EX, tmp_path, (r"^(    vehicle: .*lightweight\.yaml)$",
                               rf"\1\n    parameters: {{aero_database: {value}}}"))


@pytest.mark.parametrize("content", ["passwd", "system passwd", "json", "format"])
def test_an_aero_database_that_is_none_is_refused_at_load_without_its_content(tmp_path, capsys, content):
    if content == "system passwd" and not Path("/etc/passwd").is_file():
        pytest.skip("no /etc/passwd here")
    database = {"passwd": lambda: _passwd(tmp_path), "system passwd": lambda: Path("/etc/passwd"),
                "json": lambda: _database(tmp_path, {"users": [PASSWD_LINE]}),
                "format": lambda: _database(tmp_path, {"format": PASSWD_LINE})}[content]()
    given = os.path.relpath(database, tmp_path)     # relative to the scenario, e.g. ../../../etc/passwd
    path = _with_database(tmp_path, given)
    found = problems(path)
    assert any(p.startswith(f"components.candidate.parameters.aero_database: {database}: ") for p in found), found
    assert main(["simulate", str(path), "-o", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert f"example.yaml: components.candidate.parameters.aero_database: {database}: " in err
    assert "root:" not in err and "daemon" not in err and "Traceback" not in err
    assert not (tmp_path / "out").exists()


def test_a_broken_aero_database_is_refused_at_load_with_the_loaders_reason(tmp_path):
    database = _database(tmp_path, {"format": "trajmatch-aero", "version": 1})
    found = problems(_with_database(tmp_path, str(database)))
    assert any(p.startswith(f"components.candidate.parameters.aero_database: {database}: ")
               and "reference.area_m2: missing" in p for p in found), found


def test_a_vehicle_files_aero_database_is_checked_at_load_naming_the_vehicle_key(tmp_path):
    vehicle = tmp_path / "vehicle.yaml"
    text = (ROOT / "models" / "vehicles" / "lightweight.yaml").read_text()
    vehicle.write_text(re.sub(r"^(  parameters:)$", rf"\1\n    aero_database: {_passwd(tmp_path)}", text,
                              count=1, flags=re.M))
    path = copy(EX, tmp_path, (r"^    vehicle: .*lightweight\.yaml$", f"    vehicle: {vehicle}"))
    found = problems(path)
    assert any(p.startswith("components.candidate.vehicle: vehicle.yaml: vehicle.parameters.aero_database: ")
               for p in found), found
    assert not any("root:" in p for p in found)


@pytest.mark.parametrize("where", ["top", "experiment"])
def test_an_atmosphere_table_that_is_none_is_refused_at_load_without_its_content(tmp_path, capsys, where):
    table = _passwd(tmp_path)
    if where == "top":
        path = copy(EX, tmp_path, (r"^  g0: 9.80665$", f"  g0: 9.80665\n  atmosphere: {table}"))
        key, name, command = "environment.atmosphere", "example.yaml", "simulate"
    else:
        path = copy(THREE, tmp_path, (r"^    initial_state: \{flight_path_angle_deg: -25.0\}$",
                                      f"    initial_state: {{flight_path_angle_deg: -25.0}}\n"
                                      f"    environment: {{atmosphere: {table}}}"))
        key, name, command = "experiments[1].environment.atmosphere", "three_entries.yaml", "optimize"
    found = problems(path)
    assert any(p.startswith(f"{key}: {table}: not an atmosphere table: line 1") for p in found), found
    assert main([command, str(path), "-o", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert f"{name}: {key}: {table}: not an atmosphere table" in err
    assert "root:" not in err and "daemon" not in err and "Traceback" not in err


def test_an_atmosphere_table_with_bad_cells_is_refused_at_load_with_the_loaders_reason(tmp_path):
    source = (ROOT / "models" / "atmosphere" / "us1976.csv").read_text().splitlines()
    header = next(i for i, line in enumerate(source) if line and not line.startswith("#"))
    table = tmp_path / "air.csv"
    table.write_text("\n".join(source[:header + 1] + [source[header + 1].replace(",", ",x", 1)]
                               + source[header + 2:]) + "\n")
    found = problems(copy(EX, tmp_path, (r"^  g0: 9.80665$", f"  g0: 9.80665\n  atmosphere: {table}")))
    assert any(p.startswith(f"environment.atmosphere: {table}: ") and f"line {header + 2}" in p
               and "is not a number" in p for p in found), found
