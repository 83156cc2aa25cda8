"""Each free parameter's 95 % interval (issue "flight-test grade estimation", item 5 and the
calibration goal; orchestrator.studies.intervals): the linear one, estimate +- 1.96 Cramer-Rao
bounds, where chi-square rises by 3.84 at both ends of its linearised profile path, else the
profile likelihood's, found by stepping out and regula falsi instead of a grid.

Before, every parameter was quoted with its linear bound only: on the shipped telemetry m's
1.96-bound interval reaches below zero and C_A_scale's covers three times its box, and over 50
noise seeds two bounds held the truth of m and C_A_scale in 0.88 of them in a wide box.
"""

import math
import sys

import numpy as np
import pytest
import yaml

import trajmatch
from orchestrator.cli import main as trajmatch_cli
from orchestrator.matching.profile import CHI_SQUARE_95, LINEAR_TOLERANCE, Z_95, linear_holds, linear_path_ends
from tests.conftest import ROOT

sys.path.insert(0, str(ROOT / "scripts"))
import make_synthetic_telemetry as generator  # noqa: E402

SCENARIO = ROOT / "models" / "scenarios" / "telemetry.yaml"


def _telemetry(tmp_path, name: str, edit=None) -> str:
    """The shipped telemetry scenario with absolute paths, edited by `edit(spec)`."""
    text = SCENARIO.read_text().replace("../vehicles/", f"{ROOT}/models/vehicles/")
    spec = yaml.safe_load(text.replace("../telemetry/", f"{ROOT}/models/telemetry/"))
    if edit is not None:
        edit(spec)
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(spec, sort_keys=False))
    return str(path)


def _inertias_only(intervals: str):
    """Only x_cm, Ixx and I free, m and C_A_scale at the truth: chi-square is near quadratic."""
    def edit(spec):
        spec["components"]["candidate"]["parameters"] = {"m": generator.TRUTH["m"],
                                                         "C_A_scale": generator.TRUTH["C_A_scale"]}
        o = spec["optimization"]
        o["free"] = ["x_cm", "Ixx", "I"]
        o["bounds"] = {k: o["bounds"][k] for k in o["free"]}
        o["intervals"] = intervals
        del o["constraints"]
        spec.pop("flight_design")
    return edit


def test_the_linear_path_ends_rise_by_the_95_point_of_a_quadratic():
    rng = np.random.default_rng(3)
    a = rng.normal(size=(5, 5))
    fisher = a @ a.T + 0.1 * np.eye(5)
    covariance = np.linalg.inv(fisher)
    z = rng.uniform(size=5)
    for k in range(5):
        for end in linear_path_ends(z, covariance, k):
            step = end - z
            assert step @ fisher @ step == pytest.approx(CHI_SQUARE_95, rel=1e-12)   # 1.96^2
            assert abs(step[k]) == pytest.approx(Z_95 * math.sqrt(covariance[k, k]), rel=1e-12)
            # the others at their conditional optimum: the gradient along them vanishes
            others = [j for j in range(5) if j != k]
            assert np.allclose((fisher @ step)[others], 0.0, atol=1e-9)


def test_the_linear_interval_holds_within_the_tolerance():
    inside = CHI_SQUARE_95 * (1 + 0.99 * LINEAR_TOLERANCE)
    outside = CHI_SQUARE_95 * (1 + 1.01 * LINEAR_TOLERANCE)
    assert linear_holds([CHI_SQUARE_95, inside])
    assert not linear_holds([CHI_SQUARE_95, outside])
    assert not linear_holds([CHI_SQUARE_95 * (1 - 1.01 * LINEAR_TOLERANCE), CHI_SQUARE_95])
    assert not linear_holds([math.nan, CHI_SQUARE_95])


def test_a_quadratic_cost_keeps_the_linear_interval_and_its_profile_agrees(tmp_path, native_fmu_path):
    auto = trajmatch.optimise(_telemetry(tmp_path, "auto", _inertias_only("auto")), tmp_path / "auto")
    assert str(auto.status) == "converged"
    for name, found in auto.intervals.items():
        value, bound = auto.parameters[name], auto.crlb[name]
        assert found["method"] == "linear", (name, found)
        assert found["lower"] == pytest.approx(value - Z_95 * bound, rel=1e-12)
        assert found["upper"] == pytest.approx(value + Z_95 * bound, rel=1e-12)
        assert all(abs(r / CHI_SQUARE_95 - 1) < 0.02 for r in found["rise"]), found["rise"]
    profiled = trajmatch.optimise(_telemetry(tmp_path, "profile", _inertias_only("profile")), tmp_path / "profile")
    for name, found in profiled.intervals.items():
        linear = auto.intervals[name]
        assert found["method"] == "profile" and found["why"] == "optimization.intervals: profile"
        width = linear["upper"] - linear["lower"]
        assert abs(found["lower"] - linear["lower"]) < 0.02 * width, name      # the cost is quadratic here
        assert abs(found["upper"] - linear["upper"]) < 0.02 * width, name
    linear = trajmatch.optimise(_telemetry(tmp_path, "linear", _inertias_only("linear")), tmp_path / "linear")
    assert {f["method"] for f in linear.intervals.values()} == {"linear"}
    assert "rise" not in linear.intervals["I"] and linear.intervals["I"]["why"] == "optimization.intervals: linear"


def _inertias_under(i_upper: float):
    """_inertias_only with I's upper bound at i_upper (its fit 5.1948, 1.96 bounds 0.009)."""
    def edit(spec):
        _inertias_only("auto")(spec)
        spec["optimization"]["bounds"]["I"] = [3.0, i_upper]
    return edit


def test_a_path_past_another_parameters_bound_is_flown_there(tmp_path, native_fmu_path):
    """x_cm's linear path moves I (correlation 0.98) by 0.0089. With I's bound 0.0087 above its
    fit the path is flown clipped at it, chi-square still rises about 3.84 (3.86, 4.13) and x_cm
    keeps its linear interval; with the bound 0.006 above, the clipped end rises 91: the bound
    narrows x_cm's interval, and its profile says by how much (its upper end 11 % of the width
    in, the lower one where the linear one is)."""
    near = trajmatch.optimise(_telemetry(tmp_path, "near", _inertias_under(5.2035)), tmp_path / "near")
    x_cm = near.intervals["x_cm"]
    assert x_cm["method"] == "linear" and "its linear path takes I past its bounds, flown at them" in x_cm["why"]
    assert linear_holds(x_cm["rise"]) and max(x_cm["rise"]) > CHI_SQUARE_95 * 1.02      # the bound shows a little
    assert near.intervals["I"]["method"] == "profile" and near.intervals["I"]["upper_open"]
    tight = trajmatch.optimise(_telemetry(tmp_path, "tight", _inertias_under(5.2008)), tmp_path / "tight")
    x_cm = tight.intervals["x_cm"]
    assert x_cm["method"] == "profile" and max(x_cm["rise"]) > 20 * CHI_SQUARE_95
    assert "not quadratic" in x_cm["why"] and "its linear path takes I past its bounds" in x_cm["why"]
    value, bound = tight.parameters["x_cm"], tight.crlb["x_cm"]
    width = 2 * Z_95 * bound
    assert x_cm["lower"] == pytest.approx(value - Z_95 * bound, abs=0.02 * width)
    assert value + Z_95 * bound - x_cm["upper"] > 0.05 * width
    assert not (x_cm["lower_open"] or x_cm["upper_open"])


def test_parameters_past_the_linearisation_get_the_profile_as_the_grid_finds_it(tmp_path, native_fmu_path, capsys):
    """The shipped fit: C_A_scale's linear interval (1.18 +- 1.6) covers its box four times over, m's
    reaches below zero; their profiles agree with --profile's grid."""
    out = tmp_path / "fit"
    assert trajmatch_cli(["optimize", _telemetry(tmp_path, "shipped"), "-o", str(out), "--profile", "m"]) == 0
    printed = capsys.readouterr().out
    import json
    summary = json.loads((out / "result.json").read_text())
    intervals, grid = summary["intervals"], summary["profile"]
    assert intervals["C_A_scale"] == {"method": "profile", "lower": 0.8, "upper": 1.2, "lower_open": True,
                                      "upper_open": True, "why": "its linear interval reaches its bound"}
    m = intervals["m"]
    assert m["method"] == "profile" and not (m["lower_open"] or m["upper_open"])
    width = grid["upper"] - grid["lower"]
    assert m["lower"] == pytest.approx(grid["lower"], abs=1e-3 * width)
    assert m["upper"] == pytest.approx(grid["upper"], abs=1e-3 * width)
    assert m["lower"] <= generator.TRUTH["m"] <= m["upper"]
    assert summary["parameters"]["m"] - Z_95 * summary["cramer_rao"]["bounds"]["all"]["m"] < 0   # linear: below 0
    assert "its linear path takes m, C_A_scale past their bounds" in intervals["x_cm"]["why"]
    assert "C_A_scale                 0.8 (bound)        1.2 (bound)  profile: its linear interval reaches its " \
           "bound" in printed


def test_estimated_noise_gets_intervals_at_the_estimated_sigmas(tmp_path, native_fmu_path):
    """With every sigma estimated the profile's chi-square is at the relaxation's sigmas (its
    minimum about N); before, a profile refused a fit that stated no noise."""
    def estimate(spec):
        for channel in spec["experiments"][0]["reference"]["channels"].values():
            channel["sigma"] = "estimate"
    fit = trajmatch.optimise(_telemetry(tmp_path, "estimated", estimate), tmp_path / "fit")
    assert str(fit.status) == "converged" and "unavailable" not in fit.summary["intervals"]
    for name, truth in generator.TRUTH.items():
        found = fit.intervals[name]
        assert found["lower"] <= truth <= found["upper"], (name, found)
    assert fit.intervals["C_A_scale"]["method"] == "profile"


def test_a_component_reference_without_stated_noise_has_none(tmp_path, native_fmu_path, capsys):
    """No chi-square, no interval: the record says why, the API has none and the command says so."""
    text = (ROOT / "models" / "scenarios" / "three_entries.yaml").read_text()
    spec = yaml.safe_load(text.replace("../vehicles/", f"{ROOT}/models/vehicles/"))
    del spec["objective"]["noise"]
    spec["optimization"]["max_iterations"] = 3
    path = tmp_path / "unstated.yaml"
    path.write_text(yaml.safe_dump(spec, sort_keys=False))
    assert trajmatch_cli(["optimize", str(path), "-o", str(tmp_path / "fit")]) == 0   # stopped: finished
    import json
    summary = json.loads((tmp_path / "fit" / "result.json").read_text())
    assert summary["intervals"] == {"unavailable": "no intervals: experiment entry_20 states no noise "
                                                   "(objective.noise): its cost is no chi-square"}
    assert "95 % intervals: none (no intervals: experiment entry_20 states no noise" in capsys.readouterr().out


def test_a_far_end_is_found_where_the_grid_finds_it(tmp_path, native_fmu_path, capsys):
    """Noise seed 3 in a wide box (m to 60 kg, C_A_scale to 5; every sigma estimated): m's fit is
    46.8 kg and its profile's lower end 9.20 kg, 2.5 linear bounds away. Before, the second step
    out (from 31.8 kg, its start the refit there) could not be flown and the end was reported
    open at 31.8, missing the truth (10 kg); in 3 of 12 seeds so. Now a step that cannot be
    flown is halved and each start carries the others on along the profile."""
    import json

    import calibrate_noise

    data = tmp_path / "flight_3.csv"
    generator.main(3, data)
    scenario = calibrate_noise.scenario_for(data, tmp_path, calibrate_noise.BOXES["wide"])
    out = tmp_path / "fit"
    assert trajmatch_cli(["optimize", str(scenario), "-o", str(out), "--profile", "m", "-q"]) == 0
    summary = json.loads((out / "result.json").read_text())
    m, grid = summary["intervals"]["m"], summary["profile"]
    assert m["method"] == "profile" and not (m["lower_open"] or m["upper_open"])
    width = grid["upper"] - grid["lower"]
    assert m["lower"] == pytest.approx(grid["lower"], abs=1e-3 * width)
    assert m["upper"] == pytest.approx(grid["upper"], abs=1e-3 * width)
    assert summary["parameters"]["m"] > 40 and m["lower"] < generator.TRUTH["m"] < m["upper"]
