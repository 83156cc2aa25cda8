"""A loaded scenario's tables cannot be changed after the load checked them (issue: reliability
round 4, item 23: `Scenario.optimization.bounds` could be set to lower > upper after loading;
an all-NaN channel was dropped without a word)."""

import pickle
from pathlib import Path

import pytest

from orchestrator.cli import main
from orchestrator.config.frozen import FrozenDict
from orchestrator.config.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "models" / "scenarios" / "example.yaml"
TELEMETRY = ROOT / "models" / "scenarios" / "telemetry.yaml"


def test_the_bounds_of_a_loaded_scenario_refuse_every_write():
    bounds = load_scenario(EXAMPLE).optimization.bounds
    with pytest.raises(TypeError):
        bounds["m"] = (14.996, 0.0)                           # type: ignore[index]
    with pytest.raises((TypeError, AttributeError)):
        bounds.update({"m": (14.996, 0.0)})                   # type: ignore[attr-defined]
    with pytest.raises((TypeError, AttributeError)):
        del bounds["m"]                                       # type: ignore[attr-defined]
    with pytest.raises(TypeError):
        bounds._data = {}                                     # type: ignore[misc]
    assert bounds["m"] == (1.0e-6, 14.996)


def test_a_scenario_with_frozen_tables_still_pickles_for_the_workers():
    scenario = load_scenario(EXAMPLE)
    again = pickle.loads(pickle.dumps(scenario))
    assert isinstance(again.optimization.bounds, FrozenDict)
    assert dict(again.optimization.bounds) == dict(scenario.optimization.bounds)


def test_an_all_nan_channel_is_bad_input_naming_it(tmp_path, capsys):
    lines = (ROOT / "models" / "telemetry" / "synthetic_flight.csv").read_text().splitlines()
    header = next(i for i, line in enumerate(lines) if not line.startswith("#"))
    column = lines[header].split(",").index("q_dps")
    rows = [line.split(",") for line in lines[header + 1:]]
    for row in rows:
        row[column] = "nan"
    (tmp_path / "reference.csv").write_text("\n".join([lines[header]] + [",".join(r) for r in rows]) + "\n")
    text = TELEMETRY.read_text().replace("../vehicles/", f"{ROOT / 'models' / 'vehicles'}/")
    scenario = tmp_path / "scenario.yaml"
    scenario.write_text(text.replace("../telemetry/synthetic_flight.csv", str(tmp_path / "reference.csv")))
    assert main(["optimize", str(scenario), "-o", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "experiments[0].reference.channels.q:" in err and "0 usable samples" in err
