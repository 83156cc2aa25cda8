"""Sensor errors of a file reference (issue "flight-test grade estimation", item 1): a bias and a
scale factor per channel and a time-tag offset for the file, each fixed or free, entering the same
residual: measured = (1 + scale) y(t - time_offset) + bias + noise.

The known-truth case is the shipped synthetic telemetry's generator with a 5-sigma q gyro bias
(0.25 deg/s) and time tags 20 ms late. Without the terms the fit is biased and its chi-square
per degree of freedom is 8; with them every parameter lands within 3 Cramer-Rao bounds of the
truth and chi-square per degree of freedom is 1.
"""

import math
import sys
from types import SimpleNamespace

import numpy as np
import pytest
import yaml

import trajmatch
from orchestrator.config.experiments import FileReference, SensorModel, SensorTerm
from orchestrator.config.scenario import load_scenario
from orchestrator.errors import InputError
from orchestrator.matching.experiments import fitted_samples, interpolate
from tests.conftest import ROOT

sys.path.insert(0, str(ROOT / "scripts"))
import make_synthetic_telemetry as generator  # noqa: E402

SCENARIO = ROOT / "models" / "scenarios" / "telemetry.yaml"
BIAS_DPS, DELAY_S = 0.25, 0.020            # 5 sigma of the q channel (0.05 deg/s); tags 20 ms late
TRUTH = {**generator.TRUTH, "bias_q@flight": math.radians(BIAS_DPS), "time_offset@flight": DELAY_S}


def _scenario(tmp_path, data, sensor: bool, **changes) -> str:
    text = yaml.safe_load(SCENARIO.read_text().replace("../vehicles/", f"{ROOT}/models/vehicles/"))
    reference = text["experiments"][0]["reference"]
    reference.update(file=str(data), window_s=[0.1, 12.0])
    if sensor:
        reference["channels"]["q"]["bias"] = [-1.0, 1.0]           # deg/s, the channel's unit
        reference["time_offset_s"] = [-0.05, 0.05]
    reference.update(changes)
    path = tmp_path / f"scenario_{sensor}_{len(changes)}.yaml"
    path.write_text(yaml.safe_dump(text, sort_keys=False))
    return str(path)


@pytest.fixture(scope="module")
def biased_late(tmp_path_factory, native_fmu_path):
    path = tmp_path_factory.mktemp("telemetry") / "biased_late.csv"
    generator.main(generator.SEED, path, bias={"q_dps": BIAS_DPS}, tag_delay_s=DELAY_S)
    return path


def test_the_terms_recover_a_gyro_bias_and_late_time_tags(biased_late, tmp_path):
    without = trajmatch.optimise(_scenario(tmp_path, biased_late, False), tmp_path / "without")
    assert without.summary["fit_quality"]["per_degree_of_freedom"] > 8       # the warning's case (README)
    assert without.summary["fit_quality"]["warning"]
    q_warning = next(w for w in without.summary["cramer_rao"]["warnings"] if "channel q:" in w)
    assert "likely a sensor bias (residual mean -5.16 sigma" in q_warning      # as README.md quotes it
    fit = trajmatch.optimise(_scenario(tmp_path, biased_late, True), tmp_path / "with")
    assert str(fit.status) == "converged"
    quality = fit.summary["fit_quality"]
    assert quality["warning"] is None and abs(quality["per_degree_of_freedom"] - 1) < 3 * quality["expected_spread"]
    errors = {k: abs(fit.parameters[k] - TRUTH[k]) / fit.crlb[k] for k in fit.parameters}
    assert set(errors) == {"m", "x_cm", "Ixx", "I", "C_A_scale", "bias_q@flight", "time_offset@flight"}
    assert max(errors.values()) < 3.0, errors
    assert fit.crlb["time_offset@flight"] < 1e-3        # the offset to better than a millisecond
    worst_without = max(abs(without.parameters[k] - TRUTH[k]) / without.crlb[k] for k in ("x_cm", "Ixx"))
    assert worst_without > 3.0                          # what the terms remove


def test_the_shipped_biased_late_file_is_this_data(biased_late):
    """models/telemetry/biased_late_flight.csv (models/scenarios/sensor_errors.yaml's) is what the
    generator writes for this bias and delay, byte for byte."""
    assert (ROOT / "models" / "telemetry" / "biased_late_flight.csv").read_bytes() == biased_late.read_bytes()


def test_simulate_at_the_fit_scores_what_the_fit_scored(biased_late, tmp_path):
    scenario = _scenario(tmp_path, biased_late, True)
    fit = trajmatch.optimise(scenario, tmp_path / "fit")
    again = trajmatch.simulate(scenario, dict(fit.parameters))
    assert again.J == pytest.approx(fit.J, rel=1e-12)
    lines = (tmp_path / "fit" / "residuals.csv").read_text().splitlines()
    assert any("(1 + scale) y(t - time_offset) + bias" in line for line in lines[:4])


def _reference(terms) -> FileReference:
    times = np.array([0.31, 0.52, 0.77, 1.43])
    return FileReference(ROOT, (SimpleNamespace(output="q"), SimpleNamespace(output="u")), times,
                         np.zeros((4, 2)), sensor=SensorModel(tuple(terms)))


def test_the_sensor_reads_the_flight_at_the_shifted_time_scaled_and_biased():
    """(1 + k) y(t - tau) + b, with y the same spline as without the terms, to the last bits."""
    grid = np.arange(0, 201) * 0.01
    values = np.column_stack([np.sin(3 * grid), np.exp(-grid)])
    flight = SimpleNamespace(times=grid, values=values, names=("q", "u"))
    reference = _reference([SensorTerm("bias_q", bounds=(-1.0, 1.0)), SensorTerm("scale_u", value=0.02),
                            SensorTerm("time_offset", bounds=(-0.1, 0.1))])
    read = fitted_samples(reference, flight, {"bias_q": 0.003, "time_offset": 0.017})
    y = interpolate(grid, values, reference.times - 0.017)
    np.testing.assert_allclose(read[:, 0], y[:, 0] + 0.003, rtol=0, atol=1e-15)
    np.testing.assert_allclose(read[:, 1], 1.02 * y[:, 1], rtol=1e-15, atol=0)
    np.testing.assert_allclose(y[:, 0], np.sin(3 * (reference.times - 0.017)), atol=2e-7)   # the spline: O(h^4)
    start = fitted_samples(reference, flight, {})           # free terms start at 0 where the bounds allow
    np.testing.assert_allclose(start[:, 1], 1.02 * interpolate(grid, values, reference.times)[:, 1], rtol=1e-15)


def test_bad_terms_are_named(tmp_path):
    data = ROOT / "models" / "telemetry" / "synthetic_flight.csv"
    cases = [({"time_offset_s": [-0.05, 0.05], "window_s": [0.0, 12.0]},
              "time_offset_s: an offset up to 0.05 s needs the flight"),
             ({"time_offset_s": "late"}, "time_offset_s: 'late' must be a number (fixed) or [lower, upper]"),
             ({"time_offset_s": [0.2, 0.1]}, "must be a number (fixed) or [lower, upper] with lower < upper"),
             ({"time_offset_s": 3.0}, "time_offset_s: 3.0 must lie within [-1, 1]")]
    for changes, message in cases:
        with pytest.raises(InputError, match=message.replace("[", r"\[").replace("(", r"\(").replace(")", r"\)")):
            load_scenario(_scenario(tmp_path, data, False, **changes))
    path = _scenario(tmp_path, data, False)
    text = yaml.safe_load(open(path))
    text["experiments"][0]["reference"]["channels"]["u"]["scale"] = [-0.9, 0.1]
    open(path, "w").write(yaml.safe_dump(text))
    with pytest.raises(InputError, match=r"channels\.u\.scale: \[-0\.9, 0\.1\] must lie within \[-0\.5, 0\.5\]"):
        load_scenario(path)


def test_free_terms_are_free_parameters_of_their_experiment(tmp_path):
    data = ROOT / "models" / "telemetry" / "synthetic_flight.csv"
    scenario = load_scenario(_scenario(tmp_path, data, True, window_s=[0.1, 12.0]))
    optimization = scenario.optimization
    assert optimization.free[-2:] == ("bias_q@flight", "time_offset@flight")
    assert optimization.bounds["bias_q@flight"] == pytest.approx((-math.radians(1), math.radians(1)), rel=1e-15)
    assert optimization.bounds["time_offset@flight"] == (-0.05, 0.05)
    assert scenario.free_value("bias_q@flight") == 0.0
    design = {"m": 10.0, "bias_q@flight": 0.001, "time_offset@flight": 0.01}
    assert scenario.fmu_design(design, "flight") == {"m": 10.0}       # the FMU is not told of them
    assert scenario.experiment_design(design, "flight") == {"m": 10.0, "bias_q": 0.001, "time_offset": 0.01}
