"""A status that means what it says (issue: one problem, one path, item 4): `converged` when
the gain left is negligible on the cost's own scale (chi-square for stated sigma), and a fit
quality that warns when chi-square per degree of freedom is far above 1."""

import json
import math
import sys
from pathlib import Path

import pytest

from orchestrator.cli import main
from orchestrator.matching.fit_quality import fit_quality
from orchestrator.matching.optimality import CHI_SQUARE_GAIN, RELATIVE_GAIN, Optimality, converged, gain_scale

ROOT = Path(__file__).resolve().parents[2]
TELEMETRY = ROOT / "models" / "scenarios" / "telemetry.yaml"
sys.path.insert(0, str(ROOT / "scripts"))


def measure(omega: float, gain: float) -> Optimality:
    return Optimality(omega, 0.0, (), (), (), gain)


@pytest.mark.parametrize("omega, gain, cost, chi_square, expected", [
    (1e-3, 0.009, 540.0, True, True),        # 0.009 chi-square left: converged, whatever the step
    (1e-3, 0.011, 540.0, True, False),
    (1e-3, 5.2e-3, 5.2e5, False, True),      # 1e-8 of J
    (1e-3, 5.3e-3, 5.2e5, False, False),
    (9e-7, 1.0, 1.0, False, True),           # no step left (a zero-residual optimum)
])
def test_the_convergence_test(omega, gain, cost, chi_square, expected):
    assert converged(measure(omega, gain), cost, chi_square, 1e-6) is expected


def test_the_gain_scales():
    assert gain_scale(540.0, True) == (CHI_SQUARE_GAIN, 1.0, "chi-square") == (0.01, 1.0, "chi-square")
    assert gain_scale(-5.0, False) == (RELATIVE_GAIN, 5.0, "cost") and RELATIVE_GAIN == 1e-8


def test_fit_quality_is_chi_square_over_its_degrees_of_freedom():
    quality = fit_quality(540.0, 552, 5)
    assert quality["degrees_of_freedom"] == 547
    assert quality["per_degree_of_freedom"] == pytest.approx(540.0 / 547, rel=1e-15)
    assert quality["expected_spread"] == pytest.approx(math.sqrt(2 / 547), rel=1e-15)
    assert quality["warning"] is None
    assert fit_quality(2.0 * 547, 552, 5)["warning"] is None              # 2.0: not above 2
    assert "far above 1" in fit_quality(2.01 * 547, 552, 5)["warning"]
    small = fit_quality(3.0 * 8, 10, 2)                                 # 1 + 5 sqrt(2/8) = 3.5
    assert small["warning"] is None and "far above 1" in fit_quality(3.6 * 8, 10, 2)["warning"]
    assert fit_quality(1.0, 3, 3)["per_degree_of_freedom"] is None        # no degree of freedom


def telemetry(tmp_path: Path, csv: Path, sigma_factor: float = 1.0) -> Path:
    from scripts.benchmarks.studies import scenario_for

    return scenario_for(tmp_path, csv, sigma_factor)


def test_a_statistically_perfect_fit_is_converged(tmp_path, native_fmu_path, capsys):
    """Seed 4 of the shipped generator: the fit ends 4.2e-6 of a bound range from the model's
    optimum (the old test, omega <= 1e-6, said `stopped`), 4.5e-12 of chi-square left to gain."""
    import make_synthetic_telemetry as synthetic

    csv = tmp_path / "seed4.csv"
    synthetic.main(4, csv)
    assert main(["optimize", str(telemetry(tmp_path, csv)), "-o", str(tmp_path / "fit"), "--quiet"]) == 0
    result = json.loads((tmp_path / "fit" / "result.json").read_text())
    optimality = result["optimality"]
    assert result["status"] == "converged"
    assert optimality["measure"] > optimality["tolerance"]                # omega alone: stopped
    assert optimality["gain_scale"] == "chi-square" and optimality["predicted_gain"] <= 0.01
    quality = result["fit_quality"]
    assert 0.8 < quality["per_degree_of_freedom"] < 1.2 and quality["warning"] is None


def test_a_fit_far_above_the_stated_noise_is_warned_of(tmp_path, capsys):
    """The shipped telemetry with every sigma stated ten times too small: chi-square per degree
    of freedom about 100, printed as a warning and in result.json; the status stays the
    solver's (the exit code too)."""
    scenario = telemetry(tmp_path, ROOT / "models" / "telemetry" / "synthetic_flight.csv", 0.1)
    assert main(["optimize", str(scenario), "-o", str(tmp_path / "fit"), "--quiet"]) == 0
    out = capsys.readouterr().out
    result = json.loads((tmp_path / "fit" / "result.json").read_text())
    quality = result["fit_quality"]
    assert quality["per_degree_of_freedom"] == pytest.approx(98.7, rel=0.01)
    assert quality["warning"].startswith("chi-square per degree of freedom 98.7 is far above 1")
    assert f"warning: {quality['warning']}" in out


def test_the_shipped_telemetry_fit_states_its_quality(tmp_path, capsys):
    assert main(["optimize", str(TELEMETRY), "-o", str(tmp_path / "fit"), "--quiet"]) == 0
    out = capsys.readouterr().out
    assert ("fit quality: chi-square 539.968 over 547 degrees of freedom (552 samples - 5 parameters): "
            "0.987 per degree of freedom (noise of the stated sigma alone gives 1 +- 0.06)") in out
    assert "warning" not in out


def test_a_chi_square_fit_ends_at_a_gain_left_below_polish_gain_where_its_estimate_stands(native_fmu_path):
    """least_squares on a chi-square ends at the first iterate with at most POLISH_GAIN (1e-7) of gain
    left: the shipped telemetry fit in 72 designs where TRF's ftol (1e-12 of the cost) took 85, and
    its estimate within 1e-3 of a Cramer-Rao bound of the one polished to that ftol."""
    import dataclasses

    import numpy as np

    from orchestrator.config.scenario import load_scenario
    from orchestrator.engines.serial import SerialEngine
    from orchestrator.matching.design_space import DesignSpace
    from orchestrator.matching.experiments import ExperimentEvaluator, ExperimentSet
    from orchestrator.matching.optimize import POLISH_GAIN, Settings, _Objective, optimise

    scenario = load_scenario(TELEMETRY)
    space = DesignSpace.for_scenario(scenario)
    settings = Settings.of(scenario.optimization)
    with ExperimentEvaluator(scenario) as evaluator:
        engine = ExperimentSet(SerialEngine(evaluator), scenario)
        start = [("box centre", space.to_design(np.full(len(space.free), 0.5)))]
        found = {gain: optimise(space, engine, start, dataclasses.replace(settings, polish_gain=gain))
                 for gain in (POLISH_GAIN, 0.0)}
        polished, full = found[POLISH_GAIN], found[0.0]
        assert polished.status == full.status == "converged"
        assert polished.best.predicted_gain <= POLISH_GAIN
        assert polished.evaluations <= 75 < full.evaluations
        z = space.to_scaled(full.best.design)
        pair = _Objective(space, engine, settings.penalty, settings.fd_step).raw_jacobian(z)
        assert pair is not None
        bounds = np.sqrt(np.diag(np.linalg.inv(pair[1].T @ pair[1])))       # scaled: the cost is chi-square
        moved = np.abs(space.to_scaled(polished.best.design) - z) / bounds
        assert moved.max() < 1e-3, dict(zip(space.free, moved, strict=True))      # 8.8e-5
