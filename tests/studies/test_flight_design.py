"""Experiment design (issue "flight-test grade estimation", item 7): candidate flights ranked by how
much each shrinks the chosen parameters' Cramer-Rao bounds (orchestrator.studies.flight_design).
Checked against a closed form (the same flight again shrinks every bound by sqrt 2) and against the
bounds of a real joint fit with the candidate flown (the prediction is the fit's Fisher matrix)."""

import copy
import json
import math
import sys

import pytest
import yaml

import trajmatch
from orchestrator.cli import main
from orchestrator.errors import InputError
from tests.conftest import ROOT

sys.path.insert(0, str(ROOT / "scripts"))
import make_synthetic_telemetry as generator  # noqa: E402

SCENARIO = ROOT / "models" / "scenarios" / "telemetry.yaml"
STEEP_DEG = -40.0


def _text() -> dict:
    """telemetry.yaml without its robustness: and flight_design: blocks."""
    text = yaml.safe_load(SCENARIO.read_text().replace("../vehicles/", f"{ROOT}/models/vehicles/")
                          .replace("../telemetry/", f"{ROOT}/models/telemetry/"))
    text.pop("robustness")
    text.pop("flight_design")
    return text


def _write(tmp_path, text: dict, name: str) -> str:
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(text, sort_keys=False))
    return str(path)


def _designed(tmp_path, **design) -> str:
    text = _text()
    text["flight_design"] = {"parameters": ["m"], "criterion": "A", **design}
    return _write(tmp_path, text, "designed")


FLIGHTS = {"flights": [{"name": "repeat"}, {"name": "spin", "initial_state": {"p_bar_rad_s": 4.0}}],
           "ranges": {"flight_path_angle_deg": [STEEP_DEG, -20.0, 3]}}


@pytest.fixture(scope="module")
def shipped_fit(tmp_path_factory, native_fmu_path):
    return trajmatch.optimise(str(SCENARIO), tmp_path_factory.mktemp("fit") / "run")


@pytest.mark.parametrize("criterion", ["A", "D"])
def test_the_same_flight_again_shrinks_every_bound_by_root_two(shipped_fit, tmp_path, criterion):
    path = _designed(tmp_path, parameters=["m", "x_cm", "I"], criterion=criterion, flights=[{"name": "repeat"}])
    ranking = trajmatch.rank_flights(path, shipped_fit.parameters)
    repeat = ranking.flights["repeat"]
    assert repeat["shrink"] == pytest.approx(math.sqrt(2), rel=1e-9)
    for p in ("m", "x_cm", "I"):
        assert repeat["bounds"][p] == pytest.approx(ranking.current[p] / math.sqrt(2), rel=1e-9)
        assert ranking.current[p] == pytest.approx(shipped_fit.crlb[p], rel=1e-9)   # the fit's own bounds


def test_a_flight_that_shrinks_m_threefold_ranks_first_and_does_so_when_flown(shipped_fit, tmp_path):
    ranking = trajmatch.rank_flights(_designed(tmp_path, **FLIGHTS), shipped_fit.parameters)
    best = ranking.flights[ranking.ranked[0]]
    assert ranking.ranked[0] == f"flight_path_angle_deg={STEEP_DEG:g}"
    assert best["shrink"] >= 3.0
    assert [ranking.flights[n]["rank"] for n in ranking.ranked] == [1, 2, 3, 4, 5]
    shrinks = [ranking.flights[n]["shrink"] for n in ranking.ranked]
    assert shrinks == sorted(shrinks, reverse=True)
    # fly it: synthetic data from that entry (the shipped file's seed: its sample times), fitted jointly
    steep = tmp_path / "steep.csv"
    generator.main(generator.SEED, steep, start={"flight_path_angle": math.radians(STEEP_DEG)})
    text = _text()
    second = copy.deepcopy(text["experiments"][0])
    second.update(name="steep", initial_state={"flight_path_angle_deg": STEEP_DEG})
    second["reference"]["file"] = str(steep)
    text["experiments"].append(second)
    joint = trajmatch.optimise(_write(tmp_path, text, "joint"), tmp_path / "joint")
    assert str(joint.status) == "converged"
    assert shipped_fit.crlb["m"] / joint.crlb["m"] >= 3.0
    # at the joint fit's design, the prediction is that fit's own Fisher matrix: the same bound
    again = trajmatch.rank_flights(_designed(tmp_path, flights=[], ranges={"flight_path_angle_deg": [STEEP_DEG,
                                                                                                      STEEP_DEG, 1]}),
                                   joint.parameters)
    assert again.flights[again.ranked[0]]["bounds"]["m"] == pytest.approx(joint.crlb["m"], rel=1e-6)


def test_the_command_on_the_shipped_scenario_prints_what_the_docs_show(shipped_fit, tmp_path, capsys):
    assert main(["rank-flights", str(SCENARIO), "--result", str(shipped_fit.out / "result.json"),
                 "-o", str(tmp_path / "out")]) == 0
    printed = capsys.readouterr().out.splitlines()
    assert printed[0] == "candidate flights like flight, A-optimal for m (66 trajectories):"
    assert printed[3].startswith(f"1     flight_path_angle_deg={STEEP_DEG:g}")
    docs = (ROOT / "docs" / "matching.md").read_text()
    assert "\n".join(printed[:-1]) in docs, "docs/matching.md, \"Experiment design\": the shown ranking"
    saved = json.loads((tmp_path / "out" / "flight_design.json").read_text())
    assert saved["status"] == "complete" and saved["flights"][0]["rank"] == 1
    assert "flight_path_angle_deg=-40" in (tmp_path / "out" / "report.html").read_text()


def test_a_twin_scenario_ranks_its_flights_too(tmp_path, native_fmu_path):
    text = yaml.safe_load((ROOT / "models" / "scenarios" / "example.yaml").read_text()
                          .replace("../vehicles/", f"{ROOT}/models/vehicles/"))
    text["flight_design"] = {"parameters": ["x_cm", "Ixx"], "flights": [
        {"name": "again"}, {"name": "steeper", "initial_state": {"flight_path_angle_deg": -35.0}}]}
    ranking = trajmatch.rank_flights(_write(tmp_path, text, "twin"))
    assert set(ranking.ranked) == {"again", "steeper"}
    assert ranking.flights["again"]["shrink"] == pytest.approx(math.sqrt(2), rel=1e-9)     # D of two parameters


@pytest.mark.parametrize("design, message", [
    ({"parameters": ["m@flight"]}, "flight_design.parameters: ['m@flight'] must list shared free parameters"),
    ({"like": "nowhere"}, "flight_design.like: 'nowhere' is not an experiment (flight)"),
    ({"flights": [{"name": "flight"}]}, "flight_design.flights: 'flight' is used twice"),
    ({"ranges": {"flight_path_angle_deg": [-40, -20, 2.5]}},
     "flight_design.ranges.flight_path_angle_deg: [-40, -20, 2.5] must be [low, high, count]"),
    ({"ranges": {"flight_path_angle_deg": [-40, -20, 40], "p_bar_rad_s": [1, 8, 40]}},
     "flight_design.ranges: 1,600 combinations, more than the limit of 1,000"),
    ({"flights": [{"name": "odd", "initial_state": {"speed_m_s": -1}}]},
     "flight_design.flights[0].initial_state.speed_m_s"),
    ({"criterion": "E", "flights": [{"name": "x"}]}, "flight_design.criterion"),
    ({"flights": [{"name": "low", "initial_state": {"altitude_ft": 200000}}]},
     "flight_design: low: starts at altitude_ft 200000, not above experiment.stop.altitude_below_ft (245000)"),
    ({"flights": [{"name": "thick", "environment": {"density_scale": 1e6}}]},
     "flight_design: thick: environment.density_scale: density_scale = 1000000.0 must be <= 1000"),
])
def test_bad_flight_designs_are_named(tmp_path, design, message):
    text = _text()
    text["flight_design"] = {"flights": [{"name": "again"}], **design}
    with pytest.raises(InputError) as error:
        trajmatch.load_scenario(_write(tmp_path, text, "bad"))
    assert message in str(error.value)


def test_a_scenario_without_candidates_is_told_so(tmp_path, capsys):
    assert main(["rank-flights", _write(tmp_path, _text(), "plain")]) == 2
    assert "flight_design: missing" in capsys.readouterr().err
