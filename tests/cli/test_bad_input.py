"""Bad input and failed runs through the command line: exit 2 or 1 with a clear message, no traceback."""

import json
import re

import pytest

from orchestrator.cli import main


def _variant(scenario_file, tmp_path, *replacements, name="variant.yaml"):
    """The test scenario with (pattern, replacement) regex substitutions applied."""
    text = scenario_file.read_text()
    for pattern, replacement in replacements:
        text, count = re.subn(pattern, replacement, text, flags=re.M)
        assert count, pattern
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.mark.parametrize("assignment, fragment", [
    ("x_cm=1e200", "design I: 6.2: I - m x_cm^2 must be > 0"),
    ("m=-1", "design m: -1.0 must be > 0"),
    ("Ixx=0", "design Ixx: 0.0 must be > 0"),
])
def test_simulate_refuses_a_design_it_can_tell_is_impossible(scenario_file, tmp_path, capsys,
                                                             assignment, fragment):
    argv = ["simulate", str(scenario_file), "--set", "m=14,I=6.2", "--set", assignment,
            "-o", str(tmp_path / "out")]
    assert main(argv) == 2
    assert fragment in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("assignment, fragment", [
    ("m=1e-300", "design m: m = 1e-300 must be >= 1e-06 kg"), ("m=1e300", "design m: m = 1e+300 must be <= "),
    ("Ixx=1e-300", "design Ixx: Ixx = 1e-300 must be >= "), ("I=1e308", "design I: I = 1e+308 must be <= ")])
def test_simulate_refuses_a_design_outside_the_fmus_limits_before_flying(scenario_file, tmp_path, capsys,
                                                                        assignment, fragment):
    """The FMU's limits of a parameter are checked where the value is given (one rule)."""
    assert main(["simulate", str(scenario_file), "--set", assignment, "-o", str(tmp_path / "out")]) == 2
    assert fragment in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_simulate_reports_a_design_that_fails_in_flight_as_a_failed_run(scenario_file, tmp_path, capsys):
    """An initial pitch rate that takes the candidate to the frame's singularity at once."""
    assert main(["simulate", str(scenario_file), "--set", "q0=-50", "-o", str(tmp_path / "out")]) == 1
    printed = capsys.readouterr()
    assert "candidate failed: candidate: stopped at t = 0.02 s: pitch angle theta" in printed.out
    assert "Traceback" not in printed.err
    assert json.loads((tmp_path / "out" / "result.json").read_text())["status"] == "failed"


def test_an_entry_speed_the_fmu_refuses_is_bad_input_at_load(scenario_file, tmp_path, capsys):
    path = _variant(scenario_file, tmp_path, (r"^  speed_m_s: .*$", "  speed_m_s: 1.0e300"))
    assert main(["simulate", str(path), "-o", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "initial_state.speed_m_s: u0 = " in err and "must be <= 100000.0 m/s" in err
    assert not (tmp_path / "out").exists()


def test_a_reference_the_fmu_cannot_fly_fails_cleanly(scenario_file, tmp_path, capsys):
    """A pitch rate that takes theta to the frame's singularity within the first steps: a
    failure in flight (what the FMU refuses at load is bad input, exit 2)."""
    path = _variant(scenario_file, tmp_path, (r"^  q_rad_s: .*$", "  q_rad_s: -50.0"))
    assert main(["simulate", str(path), "-o", str(tmp_path / "out")]) == 1
    err = capsys.readouterr().err
    assert "the reference component 'target' failed" in err and "Traceback" not in err


def test_optimize_with_no_scored_candidate_fails_with_the_first_reason(scenario_file, tmp_path, capsys):
    """Every candidate's initial pitch rate (a free parameter) takes it to the frame's singularity."""
    path = _variant(scenario_file, tmp_path,
                    (r"^  free: \[m, x_cm, Ixx, I\]$", "  free: [m, x_cm, Ixx, I, q0]"),
                    (r"^(    Ixx: \[0.5, 0.8\])$", "\\1\n    q0: [-60.0, -50.0]"),
                    (r"max_iterations: \d+", "max_iterations: 2"))
    out = tmp_path / "out"
    assert main(["optimize", str(path), "-o", str(out), "--quiet"]) == 1
    result = json.loads((out / "result.json").read_text())
    assert result["status"] == "failed"
    assert result["message"].startswith("no candidate could be scored; the first failure: candidate:")
    assert "pitch angle theta" in result["message"]
    assert "status: failed (no candidate could be scored" in capsys.readouterr().out


def test_a_start_outside_the_bounds_is_bad_input(scenario_file, tmp_path, capsys):
    path = _variant(scenario_file, tmp_path, (r"start: similarity .*$",
                                              "start: {m: 100.0, x_cm: 0.0, Ixx: 0.6, I: 5.0}"))
    assert main(["optimize", str(path), "-o", str(tmp_path / "out"), "--quiet"]) == 2
    assert "optimization.start.m: 100.0 is outside its bounds [1e-06, 14.996]" in capsys.readouterr().err


@pytest.mark.parametrize("stop_ft", ["400000", "450000"])
def test_a_stop_altitude_not_below_the_start_is_bad_input(scenario_file, tmp_path, capsys, stop_ft):
    path = _variant(scenario_file, tmp_path, (r"altitude_below_ft: \d+", f"altitude_below_ft: {stop_ft}"))
    assert main(["optimize", str(path), "-o", str(tmp_path / "out"), "--quiet"]) == 2
    assert (f"experiment.stop.altitude_below_ft: {stop_ft} must be below initial_state.altitude_ft "
            f"(400000)") in capsys.readouterr().err


@pytest.mark.parametrize("pattern, replacement, fragment", [
    (r"^  name: .*$", "  name: 42", "scenario.name: 42 must be a string"),
    (r"^  name: .*$", "  name: [a, b]", "scenario.name: ['a', 'b'] must be a string"),
])
def test_a_name_that_is_not_a_string_is_bad_input(scenario_file, tmp_path, capsys, pattern, replacement,
                                                  fragment):
    path = _variant(scenario_file, tmp_path, (pattern, replacement))
    assert main(["similarity", str(path)]) == 2
    assert fragment in capsys.readouterr().err


def test_a_vehicle_name_that_is_not_a_string_is_bad_input(scenario_file, tmp_path, capsys):
    vehicle = tmp_path / "vehicle.yaml"
    source = re.search(r"vehicle: (.*lightweight\.yaml)", scenario_file.read_text()).group(1)
    vehicle.write_text(re.sub(r"^  name: .*$", "  name: 7", open(source).read(), flags=re.M))
    path = _variant(scenario_file, tmp_path, (r"vehicle: .*lightweight\.yaml", f"vehicle: {vehicle}"))
    assert main(["similarity", str(path)]) == 2
    assert "vehicle.yaml: vehicle.name: 7 must be a string" in capsys.readouterr().err


@pytest.mark.parametrize("option, value, fragment", [
    ("--workers", "0", "--workers 0: must be >= 1"),
    ("--workers", "-3", "--workers -3: must be >= 1"),
    ("--multistart", "-1", "--multistart -1: must be >= 0"),
])
def test_optimize_refuses_counts_out_of_range(scenario_file, tmp_path, capsys, option, value, fragment):
    assert main(["optimize", str(scenario_file), "-o", str(tmp_path / "out"), option, value]) == 2
    assert fragment in capsys.readouterr().err
    assert not (tmp_path / "out").exists() and not list(tmp_path.glob(".out.*"))
