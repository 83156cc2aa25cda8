"""Starts for several flights (issue "flight-test grade estimation", item 6): two synthetic flights
fitted from the box centre. Jointly from there the fit stopped at J 3.1e8 (about 2,200 expected),
x_cm 3,162 Cramer-Rao bounds (CRB) from the truth; fitted one flight at a time first (the default,
orchestrator.studies.sequential), it ends converged with the truth within 3 CRB."""

import math
import sys

import pytest
import yaml

import trajmatch
from orchestrator.config.scenario import load_scenario
from orchestrator.errors import InputError
from orchestrator.studies.sequential import alone, applies
from tests.conftest import ROOT

sys.path.insert(0, str(ROOT / "scripts"))
import make_synthetic_telemetry as generator  # noqa: E402

SCENARIO = ROOT / "models" / "scenarios" / "telemetry.yaml"
TRUTH = {"m": 12.5, "x_cm": -0.08, "Ixx": 0.66, "I": 5.9, "C_A_scale": 1.07}
STEEP = {"flight_path_angle_deg": -40.0, "p_bar_rad_s": 4.0, "q_rad_s": 0.02}     # the second entry


def _scenario(tmp_path, files: dict, **optimization) -> str:
    """telemetry.yaml with one experiment per file (name -> (csv, initial_state overrides))."""
    text = yaml.safe_load(SCENARIO.read_text().replace("../vehicles/", f"{ROOT}/models/vehicles/"))
    template = text["experiments"][0]
    text["experiments"] = []
    for name, (path, state) in files.items():
        experiment = yaml.safe_load(yaml.safe_dump(template))
        experiment.update(name=name, **({"initial_state": state} if state else {}))
        experiment["reference"]["file"] = str(path)
        text["experiments"].append(experiment)
    text["optimization"].update(optimization)
    text.pop("robustness")
    path = tmp_path / f"two_{len(files)}_{len(optimization)}.yaml"
    path.write_text(yaml.safe_dump(text, sort_keys=False))
    return str(path)


@pytest.fixture(scope="module")
def flights(tmp_path_factory, native_fmu_path):
    folder = tmp_path_factory.mktemp("flights")
    first, steep = folder / "flight.csv", folder / "steep.csv"
    generator.main(5, first, truth=TRUTH, rate_hz=20.0)
    generator.main(6, steep, truth=TRUTH, rate_hz=20.0,
                   start={"flight_path_angle": math.radians(STEEP["flight_path_angle_deg"]),
                          "p_bar": STEEP["p_bar_rad_s"], "q": STEEP["q_rad_s"]})
    return {"flight": (first, None), "steep": (steep, STEEP)}


def test_two_flights_from_the_box_centre_reach_the_truth(flights, tmp_path):
    clean = trajmatch.optimise(_scenario(tmp_path, {"flight": flights["flight"]}), tmp_path / "one")
    fit = trajmatch.optimise(_scenario(tmp_path, flights), tmp_path / "two")
    assert str(fit.status) == "converged"
    errors = {k: abs(fit.parameters[k] - TRUTH[k]) / fit.crlb[k] for k in TRUTH}
    assert max(errors.values()) < 3.0, errors
    assert fit.summary["fit_quality"]["warning"] is None
    record = fit.summary["sequential_start"]
    assert list(record["order"]) == ["flight", "steep"]     # least informative first
    assert record["log_det"]["flight"] < record["log_det"]["steep"]
    assert [f["status"] for f in record["fits"]] == ["converged", "converged"]
    trajectories = record["trajectories"] + 2 * fit.summary["evaluations"]
    assert trajectories <= 3 * clean.summary["evaluations"], (trajectories, clean.summary["evaluations"])


def test_the_joint_fit_alone_ends_in_a_wrong_minimum_that_the_fit_quality_names(flights, tmp_path):
    fit = trajmatch.optimise(_scenario(tmp_path, flights, sequential=False), tmp_path / "joint")
    assert "sequential_start" not in fit.summary
    assert fit.J > 1e6                                      # about 2,200 expected of the noise
    assert "far above 1" in fit.summary["fit_quality"]["warning"]


def test_one_experiment_alone_keeps_its_parameters_and_their_constraints(flights, tmp_path):
    path = _scenario(tmp_path, flights, per_experiment=["C_A_scale"])
    scenario = load_scenario(path)
    single = alone(scenario, "steep")
    assert [e.name for e in single.experiments] == ["steep"]
    assert single.optimization.free == ("m", "x_cm", "Ixx", "I", "C_A_scale@steep")
    assert set(single.optimization.bounds) == set(single.optimization.free)
    assert [c.name for c in single.optimization.constraints] == ["I_lower", "I_upper"]
    assert applies(scenario, "box_centre") and not applies(scenario, {"m": 5.0})
    assert not applies(single, "box_centre")                # one experiment: nothing to order


def test_sequential_must_be_true_or_false(flights, tmp_path):
    with pytest.raises(InputError) as error:
        load_scenario(_scenario(tmp_path, flights, sequential="yes"))
    assert "optimization.sequential: 'yes' must be true or false" in str(error.value)


def test_the_sequential_record_is_printed_and_valid(flights, tmp_path, capsys):
    import json

    import jsonschema

    from orchestrator.cli import main

    assert main(["optimize", _scenario(tmp_path, flights), "-o", str(tmp_path / "cli")]) == 0
    printed = capsys.readouterr().out
    assert "started one experiment at a time, least informative first: flight (converged, J " in printed
    schema = json.loads((ROOT / "docs" / "result.schema.json").read_text())
    result = json.loads((tmp_path / "cli" / "result.json").read_text())
    jsonschema.Draft202012Validator(schema).validate(result)
    assert result["sequential_start"]["order"] == ["flight", "steep"]
    assert "started one experiment at a time" in (tmp_path / "cli" / "report.html").read_text()
