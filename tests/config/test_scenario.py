"""Scenario files: parsed once, every problem reported at once with its key path."""

import math
import shutil
from pathlib import Path

import pytest
import yaml

from orchestrator.cli import main
from orchestrator.config.scenario import FT, load_scenario
from orchestrator.errors import InputError

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "models" / "scenarios" / "example.yaml"


def _copy_models(tmp_path: Path) -> Path:
    """A writable copy of models/ so relative vehicle paths keep resolving."""
    shutil.copytree(ROOT / "models" / "vehicles", tmp_path / "models" / "vehicles")
    (tmp_path / "models" / "scenarios").mkdir(parents=True)
    return tmp_path / "models" / "scenarios"


def _write(folder: Path, data: dict, name="bad.yaml") -> Path:
    path = folder / name
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def test_example_parses_into_the_method_setup():
    s = load_scenario(EXAMPLE)
    assert s.experiment.stop_altitude_m == pytest.approx(245_000 * FT, rel=1e-15)
    assert s.initial_state.altitude_m == pytest.approx(400_000 * FT, rel=1e-15)
    assert s.objective.weights == (0, 0, 0, 0, 0, 1, 1, 1, 1, 1, 1)
    assert s.optimization.bounds["x_cm"] == (-0.125, 0.125)
    assert [c.name for c in s.optimization.constraints] == ["I_lower", "I_upper"]
    target = s.fmu_parameters("target")
    assert (target["m"], target["Ixx"], target["I"]) == (149.96, 2.56, 22.477)
    assert target["theta0"] == pytest.approx(-0.3839724354387525, rel=1e-15)   # -25 + 3 deg
    assert target["u0"] == s.fmu_parameters("candidate")["u0"]                  # same start


def test_every_problem_is_reported_at_once_with_key_path_and_value(tmp_path):
    folder = _copy_models(tmp_path)
    data = yaml.safe_load(EXAMPLE.read_text())
    data["optimization"]["bounds"]["Ixx"] = [0.9, 0.8]
    data["initial_state"]["speed_m_s"] = -7000
    data["experiment"]["step_s"] = "fast"
    data["objective"]["candidate"] = "decoy"
    data["components"]["target"]["vehicle"] = "../vehicles/missing.yaml"
    data["experiment"]["colour"] = "red"
    data["optimization"]["start"] = "anywhere"
    path = _write(folder, data)
    with pytest.raises(InputError) as caught:
        load_scenario(path)
    message = str(caught.value)
    for expected in ["bad.yaml: optimization.bounds.Ixx: lower 0.9 >= upper 0.8",
                     "bad.yaml: initial_state.speed_m_s: -7000 must be > 0",
                     "bad.yaml: experiment.step_s: 'fast' must be a finite number",
                     "bad.yaml: objective.candidate: 'decoy' is not a component",
                     "bad.yaml: components.target.vehicle: '../vehicles/missing.yaml': file",
                     "bad.yaml: experiment.colour: unknown key",
                     "bad.yaml: optimization.start: 'anywhere' must be"]:
        assert expected in message, message
    assert len(caught.value.problems) == 7


def test_vehicle_file_problems_are_named_with_both_files(tmp_path):
    folder = _copy_models(tmp_path)
    vehicle = tmp_path / "models" / "vehicles" / "lightweight.yaml"
    data = yaml.safe_load(vehicle.read_text())
    data["vehicle"]["parameters"]["Ixx"] = -1.0
    del data["vehicle"]["parameters"]["m"]
    vehicle.write_text(yaml.safe_dump(data))
    path = _write(folder, yaml.safe_load(EXAMPLE.read_text()))
    with pytest.raises(InputError) as caught:
        load_scenario(path)
    message = str(caught.value)
    assert "components.candidate.vehicle: lightweight.yaml: vehicle.parameters.Ixx: -1.0 must be > 0" in message
    assert "lightweight.yaml: vehicle.parameters.m: missing" in message


def test_malformed_yaml_and_non_mapping_files(tmp_path):
    broken = tmp_path / "broken.yaml"
    broken.write_text("scenario: [unclosed\n")
    with pytest.raises(InputError, match="not valid YAML"):
        load_scenario(broken)
    listing = tmp_path / "list.yaml"
    listing.write_text("- a\n- b\n")
    with pytest.raises(InputError, match="top level must be a mapping"):
        load_scenario(listing)


def test_nothing_in_a_file_is_executed(tmp_path):
    hostile = tmp_path / "hostile.yaml"
    hostile.write_text("scenario: !!python/object/apply:os.system ['echo owned']\n")
    with pytest.raises(InputError, match="not valid YAML"):
        load_scenario(hostile)


def test_cli_bad_input_exits_2_with_a_message_and_no_traceback(tmp_path, capsys):
    folder = _copy_models(tmp_path)
    data = yaml.safe_load(EXAMPLE.read_text())
    data["optimization"]["bounds"]["m"] = [20, 10]
    path = _write(folder, data)
    code = main(["optimize", str(path), "-o", str(tmp_path / "out"), "--quiet"])
    captured = capsys.readouterr()
    assert code == 2
    assert "optimization.bounds.m: lower 20 >= upper 10" in captured.err
    assert "Traceback" not in captured.err
    assert not (tmp_path / "out").exists()


def _earth_copy(tmp_path, environment=None, initial=None):
    data = yaml.safe_load(EXAMPLE.read_text())
    data["environment"].update(environment or {})
    data["initial_state"].update(initial or {})
    data["initial_state"] = {k: v for k, v in data["initial_state"].items() if v is not None}
    return _write(_copy_models(tmp_path), data)


def test_round_earth_keys_reach_the_fmu_parameters(tmp_path):
    s = load_scenario(_earth_copy(tmp_path, {"earth": "wgs84"},
                                  {"latitude_deg": 28.5, "longitude_deg": -80.6, "heading_deg": 90.0,
                                   "psi_deg": None}))
    target = s.fmu_parameters("target")
    assert target["earth"] == "wgs84"
    assert target["latitude0"] == pytest.approx(math.radians(28.5), rel=1e-15)
    assert target["longitude0"] == pytest.approx(math.radians(-80.6), rel=1e-15)
    assert target["psi0"] == pytest.approx(math.radians(90.0), rel=1e-15)


@pytest.mark.parametrize("environment, initial, expected", [
    ({}, {"latitude_deg": 10.0}, "initial_state.latitude_deg: needs a round Earth"),
    ({}, {"heading_deg": 10.0}, "initial_state.heading_deg: needs a round Earth"),
    ({"earth": "wgs84"}, {"latitude_deg": 91.0}, "initial_state.latitude_deg: 91.0 must be <= 90"),
    ({"earth": "wgs84"}, {"heading_deg": 10.0}, "initial_state.heading_deg: give heading_deg or psi_deg"),
    ({"earth": "round"}, {}, "environment.earth: 'round' must be one of flat, spherical, wgs84"),
])
def test_bad_earth_combinations_exit_2(tmp_path, capsys, environment, initial, expected):
    path = _earth_copy(tmp_path, environment, initial)
    assert main(["similarity", str(path)]) == 2
    assert expected in capsys.readouterr().err
