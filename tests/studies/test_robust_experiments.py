"""The Monte Carlo and the robust design on scenarios with experiments (issue "one problem, one
path", item 3: robustness and --robust on every scenario).

Before, both refused a scenario with experiments ("takes a single-experiment scenario"). Now a
sample is one set of errors flown in every experiment and stacked as the fit stacks it: an
entry-state or environment error moves each experiment's own value by the same amount
(orchestrator.matching.experiments.experiment_case), a design error the one vehicle; against a
file only the candidate moves. The checks fly the same dispersed conditions by hand, from
scenario files written with them, so they do not go through the code under test.
"""

import csv
import dataclasses
import json
import math

import numpy as np
import pytest
import yaml

import trajmatch
from orchestrator.cli import main
from orchestrator.config.robustness import KEYS
from orchestrator.config.scenario import load_scenario
from orchestrator.errors import InputError
from orchestrator.matching.cases import Case
from orchestrator.matching.evaluation import Evaluation
from orchestrator.matching.experiments import experiment_case
from orchestrator.studies.robust_design import RobustObjective
from orchestrator.studies.sampling import sample
from tests.conftest import ROOT

SCENARIOS = ROOT / "models" / "scenarios"
TELEMETRY, THREE = SCENARIOS / "telemetry.yaml", SCENARIOS / "three_entries.yaml"
FIT = {"m": 11.33, "x_cm": -0.0502, "Ixx": 0.6194, "I": 5.198, "C_A_scale": 1.0}


def _run(*argv) -> int:
    return main([str(a) for a in argv])


def _rows(folder) -> dict:
    with open(folder / "points.csv", newline="") as handle:
        return {row["key"]: row for row in csv.DictReader(handle)}


def _copy(tmp_path, source, change) -> str:
    """The shipped scenario with absolute paths, as YAML data changed by `change(data)`."""
    data = yaml.safe_load(source.read_text())
    for component in data["components"].values():
        if "vehicle" in component:
            component["vehicle"] = str((source.parent / component["vehicle"]).resolve())
    for e in data["experiments"]:
        if isinstance(e["reference"], dict):
            e["reference"]["file"] = str((source.parent / e["reference"]["file"]).resolve())
    change(data)
    path = tmp_path / f"{source.stem}_{len(list(tmp_path.iterdir()))}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return str(path)


def test_a_case_moves_each_experiment_from_its_own_start():
    scenario = load_scenario(THREE)
    top = scenario.initial_state.flight_path_angle
    case = Case(design={**FIT, "m@x": 1.0}, start={"flight_path_angle": top + 0.001, "q": 0.025},
                shared={"density_scale": 1.05, "C_N_scale": 1.01})
    for e in scenario.experiments:
        moved = experiment_case(scenario, case, e.name)
        assert moved.experiment == e.name and moved.design == FIT
        assert moved.start["flight_path_angle"] == pytest.approx(e.initial_state.flight_path_angle + 0.001,
                                                                 abs=1e-15)
        assert moved.start["q"] == pytest.approx(0.025, abs=1e-15)      # the same start rate in all three
        assert moved.shared == {"density_scale": 1.05, "C_N_scale": 1.01}
    assert {e.initial_state.flight_path_angle for e in scenario.experiments} == \
        {math.radians(a) for a in (-20.0, -25.0, -30.0)}


@pytest.fixture(scope="module")
def three_robustness(tmp_path_factory, native_fmu_path):
    out = tmp_path_factory.mktemp("robustness") / "three"
    assert _run("robustness", THREE, "--samples", 2, "-o", out, "--quiet", "--serial") == 0
    return out


def test_a_sample_over_three_experiments_is_the_sum_of_its_three_flights(three_robustness, tmp_path):
    """Sample 0's J is what simulate gives for a scenario file written with its drawn values: each
    experiment's entry angle moved by the drawn error, the drawn density, the drawn design."""
    row = _rows(three_robustness)["sample/0"]
    shift = float(row["flight_path_angle_deg"]) - (-25.0)

    def dispersed(data):
        for e in data["experiments"]:
            e["initial_state"]["flight_path_angle_deg"] += shift
            e["initial_state"]["q_rad_s"] = float(row["q_rad_s"])
        data["initial_state"]["q_rad_s"] = float(row["q_rad_s"])
        data["environment"]["density_scale"] = float(row["density_scale"])
        data["components"]["candidate"]["parameters"] = {"C_N_scale": float(row["C_N_scale"])}
        del data["robustness"]

    design = {k: float(row[k]) for k in ("m", "x_cm", "Ixx", "I")}
    by_hand = trajmatch.simulate(_copy(tmp_path, THREE, dispersed), design)
    assert row["status"] == "ok"
    assert float(row["J"]) == pytest.approx(by_hand.J, rel=1e-12)
    assert float(row["J"]) == pytest.approx(sum(e["J"] for e in by_hand.summary["experiments"].values()), rel=1e-12)


def test_the_nominal_point_over_experiments_is_simulate(three_robustness):
    row = _rows(three_robustness)["nominal"]
    design = {k: float(row[k]) for k in ("m", "x_cm", "Ixx", "I")}
    assert float(row["J"]) == pytest.approx(trajmatch.simulate(THREE, design).J, rel=1e-12)
    summary = json.loads((three_robustness / "robustness.json").read_text())
    assert summary["status"] == "complete" and summary["ok"] == 2


def test_against_a_file_only_the_candidate_moves(tmp_path, native_fmu_path):
    """One dispersion (the candidate's density): the sample's J is simulate's with that density."""
    def one_dispersion(data):
        data["robustness"]["dispersions"] = {"density_scale": {"distribution": "normal", "sigma": 0.02,
                                                               "applies_to": "candidate"}}
    scenario = _copy(tmp_path, TELEMETRY, one_dispersion)
    result = trajmatch.robustness(scenario, tmp_path / "r", design=FIT, samples=1)
    row = _rows(tmp_path / "r")["sample/0"]
    density = float(row["density_scale"])
    assert density != 1.0

    def with_density(data):
        data["environment"]["density_scale"] = density
        del data["robustness"]
    assert float(row["J"]) == pytest.approx(trajmatch.simulate(_copy(tmp_path, TELEMETRY, with_density), FIT).J,
                                            rel=1e-12)
    assert float(_rows(tmp_path / "r")["nominal"]["J"]) == pytest.approx(trajmatch.simulate(TELEMETRY, FIT).J,
                                                                         rel=1e-12)
    assert result.samples == 1


def test_a_free_aero_scale_is_dispersed_around_the_designs_value():
    """C_A_scale free in the fit and dispersed for the candidate: around the design's 1.15, in the
    design. Before, the candidate's override replaced the design's value by 1 + error."""
    scenario = load_scenario(THREE)
    robustness = dataclasses.replace(scenario.robustness, dispersions=tuple(
        dataclasses.replace(d, key="C_A_scale", spread=0.02) for d in scenario.robustness.dispersions[:1]))
    assert KEYS["C_A_scale"][0] == "aero"
    drawn = sample(robustness, scenario, {**FIT, "C_A_scale": 1.15}, 0, 0)
    assert "C_A_scale" not in drawn.case.candidate
    assert abs(drawn.case.design["C_A_scale"] - 1.15) < 0.02 * 1.15 + 1e-12     # uniform, relative
    assert drawn.case.design["C_A_scale"] != 1.15


def test_the_mean_cost_has_a_residual_whose_square_it_is():
    """k = 0: (r_1, ..., r_N) / sqrt(N) squared and summed is the mean of the N costs, so the
    solver has a Jacobian and a convergence test; k > 0: no residual (a standard deviation)."""
    rng = np.random.default_rng(1)
    evaluations = []
    for _ in range(3):
        r = rng.normal(size=12)
        channels = np.repeat(np.arange(3, dtype=np.int16), 4)
        J_channels = tuple(float(np.sum(r[channels == c] ** 2)) for c in range(3)) + (0.0,) * 8
        evaluations.append(Evaluation({}, True, float(r @ r), J_channels, 0.1, (0.1,) * 11, "", r, channels))
    scenario = load_scenario(THREE)
    mean = RobustObjective(None, scenario, scenario.robustness, 3, 0).aggregate({}, evaluations)
    assert mean.residual @ mean.residual == pytest.approx(np.mean([e.J for e in evaluations]), rel=1e-14)
    assert mean.J == pytest.approx(np.mean([e.J for e in evaluations]), rel=1e-14)
    spread = RobustObjective(None, scenario, scenario.robustness, 3, 0, k=1.0).aggregate({}, evaluations)
    assert spread.residual is None


def test_robust_design_of_a_fit_lowers_its_mean_cost(tmp_path, native_fmu_path):
    """optimize --robust on three experiments (least_squares): from the fit, the mean cost over
    the N cases is lower at the robust optimum than at the fit, the convergence test passed on
    the mean's residual, and result.json states both optima and their comparison."""
    out = tmp_path / "robust"
    assert _run("optimize", THREE, "-o", out, "--quiet", "--robust", 3, "--robust-check", 2) == 0
    result = json.loads((out / "result.json").read_text())
    robust = result["robust"]
    assert robust["status"] == result["status"] == "converged"
    assert robust["samples"] == 3 and robust["comparison"]["samples"] == 2
    assert set(robust["comparison"]["designs"]) == {"nominal", "robust"}
    assert robust["nominal_optimum"]["m"] == pytest.approx(10.0, rel=1e-6)     # the fit recovers the target
    scenario = load_scenario(THREE)
    full = {**scenario.design("candidate")}
    with trajmatch_engine(scenario) as engine:
        objective = RobustObjective(engine, scenario, scenario.robustness, 3, scenario.robustness.seed)
        at_fit, at_robust = objective.map([{**full, **robust["nominal_optimum"]}, {**full, **robust["robust_optimum"]}])
    assert at_robust.J == pytest.approx(result["J"], rel=1e-12)
    assert at_robust.J < at_fit.J
    assert result["fit_quality"]["chi_square"] < 1e-6      # of the fit, not of the robust design


def trajmatch_engine(scenario):
    """The experiments of `scenario` flown here (an ExperimentSet over a serial case engine)."""
    from contextlib import contextmanager

    from orchestrator.jobs import scenario_fmu
    from orchestrator.matching.experiments import ExperimentSet, case_evaluator

    @contextmanager
    def engine():
        with case_evaluator(scenario, scenario_fmu(scenario)) as evaluator:
            class Here:
                def stream(self, items):
                    return ((key, evaluator.evaluate_case(case)) for key, case in items)
            yield ExperimentSet(Here(), scenario)
    return engine()


def test_a_dispersion_of_a_per_experiment_parameter_is_refused(tmp_path, capsys):
    def per_experiment_roll_inertia(data):
        data["optimization"]["per_experiment"] = ["Ixx"]
    scenario = _copy(tmp_path, THREE, per_experiment_roll_inertia)
    assert _run("robustness", scenario, "-o", tmp_path / "r") == 2
    assert "robustness.dispersions.Ixx: Ixx is free per experiment" in capsys.readouterr().err
    with pytest.raises(InputError, match="robustness.dispersions.Ixx: Ixx is free per experiment"):
        trajmatch.optimise(scenario, tmp_path / "o", robust=2)
    assert not (tmp_path / "o").exists()
