"""optimize end to end: outputs, multistart, the process pool (Ctrl-C: tests/cli/test_interrupt.py)."""

import json
from pathlib import Path

import numpy as np
import pytest

from orchestrator.cli import main
from orchestrator.config.scenario import load_scenario
from orchestrator.engines.pool import ProcessPoolEngine
from orchestrator.engines.serial import SerialEngine
from orchestrator.matching.cases import CaseEvaluator

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "models" / "scenarios" / "example.yaml"
RESULT_KEYS = {"status", "message", "J", "J_initial", "epsilon", "parameters", "initial_guess",
               "active_bounds", "iterations", "evaluations", "wall_time_s", "fmu_sha256",
               "config_sha256", "versions", "local_optima", "history"}


@pytest.mark.slow
def test_optimize_with_multistart_writes_every_output(tmp_path, fmu_path, capsys):
    out = tmp_path / "opt"
    assert main(["optimize", str(EXAMPLE), "-o", str(out), "--multistart", "1", "--quiet"]) == 0
    result = json.loads((out / "result.json").read_text())
    assert RESULT_KEYS <= result.keys()
    assert result["J"] < result["J_initial"]
    assert [o["start"] for o in result["local_optima"]] == ["similarity", "spread 1"]
    fallback = result["identifiability"]["flat_fallback"]     # flat parameters at their similarity values
    best = min(o["J"] for o in result["local_optima"])
    assert result["J"] == (fallback["cost_after"] if fallback["applied"] else best)
    assert fallback["cost_after"] <= 1.01 * best
    assert result["config_sha256"] == load_scenario(EXAMPLE).sha256
    for name in ("trajectories.csv", "residuals.csv", "channels.png", "flight.png", "J_history.png", "report.html"):
        assert (out / name).stat().st_size > 0
    printed = capsys.readouterr().out
    assert "Ixx/(I - m x_cm^2)" in printed and "Local optima:" in printed
    assert _residuals_J(out / "residuals.csv", "optimum") == pytest.approx(result["J"], rel=1e-12)


def _residuals_J(path: Path, run: str) -> float:
    """J from residuals.csv: the trapezoid rule over its grid of each residual column squared
    (the example's weights are 1 on every channel it lists), checking each is run - target."""
    lines = [line for line in path.read_text().splitlines() if not line.startswith("#")]
    header = lines[0].split(",")
    values = np.array([[float(v) for v in line.split(",")] for line in lines[1:]])
    times, J = values[:, 0], 0.0
    weights = np.zeros(len(times))
    weights[:-1] += np.diff(times) / 2
    weights[1:] += np.diff(times) / 2
    for i, name in enumerate(header):
        if name.startswith("residual_"):
            channel, unit = name.removeprefix("residual_").split(" ")
            assert header[i - 1] == f"{run}_{channel} {unit}" and header[i - 2] == f"target_{channel} {unit}"
            assert np.array_equal(values[:, i], values[:, i - 1] - values[:, i - 2])
            J += float(np.sum(weights * values[:, i] ** 2))
    return J


def test_process_pool_gives_the_serial_numbers(fmu_path):
    scenario = load_scenario(EXAMPLE)
    designs = [{"m": 14.996, "x_cm": x, "Ixx": 0.7, "I": 6.2} for x in (-0.1, -0.05, 0.0)]
    with CaseEvaluator(scenario, fmu_path) as evaluator:
        serial = SerialEngine(evaluator).map(designs)
    pool = ProcessPoolEngine(scenario, fmu_path, 2)
    try:
        parallel = pool.map(designs)
    finally:
        pool.close()
    assert [e.J for e in parallel] == [e.J for e in serial]
    assert [e.epsilon_channels for e in parallel] == [e.epsilon_channels for e in serial]
