"""A fit's result.json (a scenario with experiments:) validates against docs/result.schema.json,
its scores are those of the flights at the fit, and an interrupted fit says where it was
stopped (issue "reliability round 4", item 24: it had no epsilon, J_channels,
epsilon_channels nor reference, and no stopped_during)."""

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import jsonschema
import pytest

from orchestrator.cli import main
from orchestrator.matching.profile import Z_95
from orchestrator.studies.intervals import STOPPED_WHY
from rv6dof.frames import STATE_NAMES
from tests.conftest import ROOT, shipped_scenario
from tests.process_group import assert_group_ended

SCHEMA = json.loads((ROOT / "docs" / "result.schema.json").read_text())
MODELS = ROOT / "models"
TRAJMATCH = Path(sys.executable).with_name("trajmatch")
TELEMETRY_CSV = str(MODELS / "telemetry" / "synthetic_flight.csv")


shipped = shipped_scenario


def strict_load(path: Path) -> dict:
    def refuse(constant):
        raise ValueError(f"not strict JSON: {constant}")

    return json.loads(path.read_text(), parse_constant=refuse)


@pytest.fixture(scope="module")
def fits(tmp_path_factory, native_fmu_path) -> dict[str, dict]:
    """result.json of `trajmatch optimize` on the shipped fits: the telemetry file, and the three
    entries with entry_25 weighted 2.5 (J = sum_e w_e J_e must weigh it)."""
    root = tmp_path_factory.mktemp("fits")
    paths = {"telemetry": shipped("telemetry.yaml", root, native_fmu_path),
             "three_entries": shipped("three_entries.yaml", root, native_fmu_path, {
                 "    initial_state: {flight_path_angle_deg: -25.0}\n":
                 "    initial_state: {flight_path_angle_deg: -25.0}\n    weight: 2.5\n"})}
    results = {}
    for name, path in paths.items():
        assert main(["optimize", str(path), "-o", str(root / name), "--quiet"]) == 0
        results[name] = strict_load(root / name / "result.json")
    return results


@pytest.mark.parametrize("name", ["telemetry", "three_entries"])
def test_a_fits_result_json_is_strict_and_valid(fits, name):
    result = fits[name]
    jsonschema.Draft202012Validator(SCHEMA).validate(result)
    assert list(result["J_channels"]) == list(STATE_NAMES) == list(result["epsilon_channels"])
    for experiment in result["experiments"].values():
        assert list(experiment["J_channels"]) == list(STATE_NAMES) == list(experiment["epsilon_channels"])


@pytest.mark.parametrize("name", ["telemetry", "three_entries"])
def test_a_fits_scores_are_those_of_its_experiments_flights(fits, name):
    """J = sum_e w_e J_e, J_c = sum_e w_e J_e,c, epsilon_c and epsilon the largest over the
    experiments; each experiment's own J is the sum of its channels (every channel of these
    references is a state)."""
    result = fits[name]
    experiments = result["experiments"]
    if name == "three_entries":
        assert [e["weight"] for e in experiments.values()] == [1.0, 2.5, 1.0]
    assert result["J"] == pytest.approx(sum(e["weight"] * e["J"] for e in experiments.values()), rel=1e-12)
    assert result["J"] == pytest.approx(sum(result["J_channels"].values()), rel=1e-12)
    for c in STATE_NAMES:
        assert result["J_channels"][c] == pytest.approx(
            sum(e["weight"] * e["J_channels"][c] for e in experiments.values()), rel=1e-12, abs=1e-300)
        assert result["epsilon_channels"][c] == max(e["epsilon_channels"][c] for e in experiments.values())
    assert result["epsilon"] == max(e["epsilon"] for e in experiments.values())
    for e in experiments.values():
        assert e["J"] == pytest.approx(sum(e["J_channels"].values()), rel=1e-12)
        assert e["epsilon"] <= max(e["epsilon_channels"].values())     # epsilon: the weighted channels'
    assert result["J"] > 0 and result["epsilon"] > 0


def test_a_fits_reference_is_each_experiments(fits):
    assert fits["telemetry"]["reference"] == {"flight": TELEMETRY_CSV}
    assert fits["telemetry"]["experiments"]["flight"]["reference"] == TELEMETRY_CSV
    target = {"m": 10.0, "x_cm": -0.05, "Ixx": 0.62, "I": 5.2}           # three_entries.yaml's target
    assert fits["three_entries"]["reference"] == dict.fromkeys(("entry_20", "entry_25", "entry_30"), target)
    assert {e["reference"] for e in fits["three_entries"]["experiments"].values()} == {"target"}


def test_the_schema_keeps_the_fit_form_strict(fits, example_optimum):
    validator = jsonschema.Draft202012Validator(SCHEMA)
    fit = fits["telemetry"]
    optimize = strict_load(example_optimum / "result.json")
    validator.validate(optimize)
    experiment = fit["experiments"]["flight"]
    broken = [
        {k: v for k, v in fit.items() if k != "epsilon"},
        {k: v for k, v in fit.items() if k != "experiments"},
        {k: v for k, v in fit.items() if k != "cramer_rao"},
        {**fit, "reference": {"m": 10.0}},                               # a design: the optimize form's
        {**fit, "reference": {"flight": 10.0}},
        {**fit, "experiments": {"flight": {k: v for k, v in experiment.items() if k != "J_channels"}}},
        {**fit, "experiments": {"flight": {**experiment, "weight": 0.0}}},
        {**fit, "cramer_rao": {"bounds": {"flight": {}}}},
        {**fit, "status": "interrupted"},                                # without stopped_during
        {**optimize, "reference": TELEMETRY_CSV},                        # a path: the fit form's
        {**optimize, "status": "interrupted"},
    ]
    for i, result in enumerate(broken):
        assert not validator.is_valid(result), i


def test_a_stop_once_the_fit_is_done_is_recorded_as_during_its_bounds(tmp_path, native_fmu_path, monkeypatch):
    """A stop request arriving while the bounds are computed (they are not split) is written as
    an interruption of that step, the fit and its bounds whole, so the exit code and the file agree."""
    import orchestrator.studies.fit as fit_module
    from orchestrator.config.scenario import load_scenario
    from orchestrator.io.output_folder import OutputFolder
    from orchestrator.jobs import Listeners, optimize_job

    requested = []
    information = fit_module.information

    def stop_during_the_bounds(*args, **kwargs):
        requested.append(True)
        return information(*args, **kwargs)

    monkeypatch.setattr(fit_module, "information", stop_during_the_bounds)
    scenario = load_scenario(shipped("telemetry.yaml", tmp_path, native_fmu_path))
    with OutputFolder(tmp_path / "out") as out:
        summary = optimize_job(scenario, out, listeners=Listeners(should_stop=lambda: bool(requested)))
    result = strict_load(tmp_path / "out" / "result.json")
    assert (result["status"], result.get("stopped_during")) == ("interrupted", "the Cramer-Rao bounds")
    jsonschema.Draft202012Validator(SCHEMA).validate(result)
    assert result["message"].startswith("interrupted (stop signal) during the Cramer-Rao bounds; every step "
                                        "had finished: converged")
    assert set(result["cramer_rao"]["bounds"]) == {"all", "flight"} and summary["status"] == "interrupted"


def _optimize_in_its_own_session(tmp_path, native_fmu_path, out):
    """`trajmatch optimize` on the shipped telemetry fit with the pythonfmu FMU, in its own
    session, stdout and stderr to files: the process and a function of what it has said."""
    scenario = shipped("telemetry.yaml", tmp_path, native_fmu_path)
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    with open(tmp_path / "stdout", "w") as stdout, open(tmp_path / "stderr", "w") as stderr:
        process = subprocess.Popen([str(TRAJMATCH), "optimize", str(scenario), "-o", str(out), "--fmu", "python"],
                                   stdout=stdout, stderr=stderr, env=env, start_new_session=True)
    return process, lambda: f"{(tmp_path / 'stdout').read_text()}\n{(tmp_path / 'stderr').read_text()[-3000:]}"


def test_ctrl_c_during_a_fit_is_recorded_with_the_step(tmp_path, native_fmu_path):
    """`trajmatch optimize` on the telemetry fit (the pythonfmu FMU: about 6 s) in its own
    session, SIGINT to its process group while the fit runs: exit 130, the best point so far
    in a valid result.json that says interrupted during the fit, nothing left behind."""
    out = tmp_path / "fit"
    process, said = _optimize_in_its_own_session(tmp_path, native_fmu_path, out)
    deadline = time.monotonic() + 60
    while not list(tmp_path.glob(".fit.partial-*")):         # the job has started
        assert process.poll() is None and time.monotonic() < deadline, said()
        time.sleep(0.02)
    time.sleep(0.5)
    assert process.poll() is None, f"finished before the signal: {said()}"
    os.killpg(process.pid, signal.SIGINT)
    assert process.wait(120) == 130, said()
    assert_group_ended(process.pid)
    assert "Traceback" not in said()
    assert not list(tmp_path.glob(".fit.*")), "a staging folder was left behind"
    result = strict_load(out / "result.json")
    assert (result["status"], result.get("stopped_during")) == ("interrupted", "the fit")
    jsonschema.Draft202012Validator(SCHEMA).validate(result)
    assert result["message"] == "interrupted (stop signal) during the fit; the best point so far is the result"
    assert result["cramer_rao"] == {"unavailable": "no Cramer-Rao bounds: the fit was stopped first"}
    assert math.isfinite(result["J"]) and result["J"] <= result["J_start"]
    assert "interrupted during the fit: result.json records it" in (tmp_path / "stdout").read_text()


def test_ctrl_c_during_the_intervals_keeps_the_linear_ones_and_says_so(tmp_path, native_fmu_path):
    """SIGINT once the telemetry fit (pythonfmu FMU) tells its intervals step: no more profile
    refits start; exit 130, the fit and its bounds whole, every parameter still without a profile
    given its linear interval with a why that says so, stopped_during the intervals' step. Before,
    a stop request waited for every profile (seconds to minutes on a costly model)."""
    out = tmp_path / "fit"
    process, said = _optimize_in_its_own_session(tmp_path, native_fmu_path, out)
    deadline = time.monotonic() + 120
    while "the parameters' 95 % intervals" not in (tmp_path / "stderr").read_text():
        assert process.poll() is None and time.monotonic() < deadline, said()
        time.sleep(0.02)
    os.killpg(process.pid, signal.SIGINT)
    assert process.wait(120) == 130, said()
    assert_group_ended(process.pid)
    assert "Traceback" not in said()
    result = strict_load(out / "result.json")
    assert (result["status"], result.get("stopped_during")) == ("interrupted", "the 95 % intervals")
    jsonschema.Draft202012Validator(SCHEMA).validate(result)
    assert set(result["cramer_rao"]["bounds"]) == {"all", "flight"}
    cut = {name: i for name, i in result["intervals"].items() if i["why"] == STOPPED_WHY}
    assert cut, result["intervals"]                            # at least the last profile never ran
    for name, found in cut.items():
        bound = result["cramer_rao"]["bounds"]["all"][name]
        assert found["method"] == "linear"
        assert found["lower"] == pytest.approx(result["parameters"][name] - Z_95 * bound, rel=1e-12)
