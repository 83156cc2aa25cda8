"""Thrust augmentation's outputs: result.json carries every free parameter (simulate --result
flies the same optimum), the motor's figures and plots, and the no-thrust vs thrust comparison."""

import json

import numpy as np
import pytest

from orchestrator.cli import main
from orchestrator.config.scenario import load_scenario
from orchestrator.fmi.master import Trajectory
from orchestrator.matching.evaluation import Evaluator
from orchestrator.report import plots
from orchestrator.report.drawing import INLINE_VARIABLE
from orchestrator.studies.thrust import speed_matched_to, thrust_study
from rv6dof.frames import STATE_NAMES
from tests.system.test_three_fmu_system import DESIGN, THRUST, _variant

G0 = 9.80665


def test_an_optimum_with_propellant_round_trips_through_simulate_result(tmp_path, capsys, monkeypatch):
    drawn = []

    def no_drawing(figure, path):     # the PNGs: test_the_motor_plots (time)
        drawn.append(path.name)
        path.write_bytes(b"")
        return path

    monkeypatch.setattr(plots, "save_figure", no_drawing)
    monkeypatch.setenv(INLINE_VARIABLE, "inline")      # drawn here, where the patch applies
    path = _variant(tmp_path, ("max_iterations: 12 ", "max_iterations: 1 "),
                    ("free: [m, x_cm, Ixx, I, propellant_mass", "free: [m, I, propellant_mass"),
                    ("altitude_below_ft: 100000", "altitude_below_ft: 200000"), ("step_s: 0.005", "step_s: 0.01"))
    assert main(["optimize", str(path), "-o", str(tmp_path / "opt"), "--quiet"]) == 0
    out = capsys.readouterr().out
    result = json.loads((tmp_path / "opt" / "result.json").read_text())
    free = load_scenario(path).optimization.free
    assert set(free) < set(result["parameters"]) == {"m", "x_cm", "Ixx", "I", "propellant_mass",
                                                      "propellant_station"}
    assert result["parameters"] == result["optimizer_optimum"]      # flat_fallback off
    assert result["parameters"]["propellant_mass"] != 6.0         # moved from the scenario's value
    assert main(["simulate", str(path), "--result", str(tmp_path / "opt" / "result.json"),
                 "-o", str(tmp_path / "sim")]) == 0
    simulated = json.loads((tmp_path / "sim" / "result.json").read_text())
    assert simulated["design"] == result["parameters"]
    assert simulated["J"] == result["J"] and simulated["epsilon"] == result["epsilon"]
    assert simulated["motor"] == result["motor"]
    # the motor rows of Table 3, the comparison, the plots
    for text in ("m_p (kg)", "x_p (m)", "m + m_p (kg)", "total impulse (N s)", "peak thrust (N)",
                 "burn time (s)", "propellant left (kg)", "No thrust (the motor's mode off) vs thrust",
                 "speed epsilon", "speed matched (|dV|/V <= 0.001) down to"):
        assert text in out, text
    comparison = result["thrust_comparison"]
    assert comparison["flights"]["thrust"]["whole"]["J"] == result["J"]
    assert comparison["flights"]["thrust"]["whole"]["epsilon_channels"] == result["epsilon_channels"]
    for name in ("motor.png", "flight.png", "channels.png"):
        assert (tmp_path / "opt" / name).exists() and (tmp_path / "sim" / name).exists(), name
    assert drawn.count("motor.png") == 2
    header = (tmp_path / "opt" / "trajectories.csv").read_text().splitlines()[0]
    assert "no_thrust_speed" in header


@pytest.fixture(scope="module")
def burn_out():
    """DESIGN (1.5 kg of propellant: burns out about 120,000 ft) with and without its motor."""
    scenario = load_scenario(THRUST)
    with Evaluator(scenario) as evaluator:
        study = thrust_study(evaluator, DESIGN)
        plain = evaluator.evaluate(DESIGN)
        yield scenario, evaluator.target, study, plain


def test_the_motor_figures_of_a_burn_out(burn_out):
    scenario, target, study, plain = burn_out
    motor = study.summary
    assert study.evaluation == plain                      # the system flight is the design's own score
    assert motor["propellant_mass_kg"] == 1.5 and motor["propellant_station_m"] == 0.05
    assert motor["propellant_left_kg"] == 0.0
    assert 0 < motor["burn_time_s"] < target.times[-1] - 1.0
    # impulse = Isp g0 m_p but for the step in which the propellant ran out (shown as 0)
    full = 250.0 * G0 * 1.5
    assert full - motor["peak_thrust_N"] * scenario.experiment.step <= motor["total_impulse_N_s"] < full
    thrust = study.flight.trajectories["candidate"].channel("thrust_applied")
    assert motor["peak_thrust_N"] == thrust.max() > 1e3
    off = study.off_flight.trajectories["candidate"]
    assert np.all(off.channel("thrust_applied") == 0.0) and np.all(off.channel("propellant_remaining") == 1.5)


def test_the_motor_plots(burn_out, tmp_path):
    _, target, study, _ = burn_out
    written = plots.motor_figure(tmp_path / "motor.png", target.times, study.series, {}, "thrust example")
    assert written.stat().st_size > 10_000
    assert set(study.series["axial_specific_force"]) == {"target", "thrust", "no thrust"}
    np.testing.assert_array_equal(study.series["axial_specific_force"]["target"],
                                  target.channel("axial_specific_force"))


def test_the_comparison_without_and_with_thrust(burn_out):
    _, target, study, _ = burn_out
    flights = study.comparison["flights"]
    old, whole = study.comparison["windows"]["old"], study.comparison["windows"]["whole"]
    assert old["points"] < whole["points"] == len(target.times)
    assert target.channel("altitude")[old["points"] - 1] <= 245000 * 0.3048 < target.channel("altitude")[
        old["points"] - 2]
    assert flights["thrust"]["whole"]["J"] == study.evaluation.J
    assert flights["no thrust"]["whole"]["J"] == study.off_evaluation.J
    for window in ("old", "whole"):
        assert flights["thrust"][window]["speed_epsilon"] < flights["no thrust"][window]["speed_epsilon"]
    assert (flights["thrust"]["speed_matched_to"]["altitude_ft"]
            < flights["no thrust"]["speed_matched_to"]["altitude_ft"])


def test_speed_matched_to_stops_at_the_first_mismatch():
    times = np.arange(5) * 1.0
    states = np.zeros((5, len(STATE_NAMES)))
    states[:, 5] = 1000.0
    altitude = np.array([5.0, 4.0, 3.0, 2.0, 1.0]) * 0.3048
    target = Trajectory(STATE_NAMES + ("altitude",), times, np.column_stack([states, altitude]))
    candidate = states.copy()
    candidate[:, 5] += [0.0, 0.5, 1.0, 1.5, 0.5]               # |dV|/V 1.5e-3 at t = 3 first
    matched = speed_matched_to(target, candidate)
    assert matched == {"altitude_ft": pytest.approx(3.0), "time_s": 2.0, "whole_window": False,
                       "max_relative_error": pytest.approx(1.5e-3)}
    whole = speed_matched_to(target, states)
    assert whole["whole_window"] and whole["altitude_ft"] == pytest.approx(1.0)
