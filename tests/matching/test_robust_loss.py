"""Wild points in a file reference (issue "flight-test grade estimation", item 2): a robust loss
(Huber, soft_l1, Cauchy with a scale in sigma) and the outlier report.

The known-truth case is the shipped generator's telemetry with 2 % of the cells off by 10-30
sigma. Least squares is pulled 3 Cramer-Rao bounds off in x_cm and Ixx and its chi-square per
degree of freedom is 5.8; soft_l1 at 3 sigma lands within 1 bound, converges, lists exactly the
injected cells beyond 5 sigma, and judges its fit by the samples within them (chi-square 1 per
degree of freedom, no warning).
"""

import json
import sys

import jsonschema
import numpy as np
import pytest
import yaml

import trajmatch
from orchestrator.config.experiments import Loss
from orchestrator.config.scenario import load_scenario
from orchestrator.errors import InputError
from orchestrator.matching.loss import plain_residual, residual_slope, rho, robust_residual, weights
from tests.conftest import ROOT

sys.path.insert(0, str(ROOT / "scripts"))
import make_synthetic_telemetry as generator  # noqa: E402

SCENARIO = ROOT / "models" / "scenarios" / "telemetry.yaml"
CHANNEL = {column: output for column, (output, *_rest) in generator.COLUMNS.items()}


def _scenario(tmp_path, data, loss=None) -> str:
    text = yaml.safe_load(SCENARIO.read_text().replace("../vehicles/", f"{ROOT}/models/vehicles/"))
    reference = text["experiments"][0]["reference"]
    reference["file"] = str(data)
    if loss is not None:
        reference["loss"] = loss
    path = tmp_path / f"scenario_{len(list(tmp_path.iterdir()))}.yaml"
    path.write_text(yaml.safe_dump(text, sort_keys=False))
    return str(path)


@pytest.mark.parametrize("kind", ["linear", "huber", "soft_l1", "cauchy"])
def test_each_loss_is_the_square_of_its_residual_and_invertible(kind):
    loss = Loss(kind, 2.5)
    r = np.concatenate([np.linspace(-40, 40, 801), [0.0, 1e-9, -3.7]])
    robust = robust_residual(loss, r)
    np.testing.assert_allclose(robust ** 2, 2.5 ** 2 * rho(kind, (r / 2.5) ** 2), rtol=1e-13, atol=1e-300)
    np.testing.assert_allclose(plain_residual(loss, robust), r, rtol=1e-12, atol=1e-12)
    small = np.array([1e-3, -2e-3])
    np.testing.assert_allclose(robust_residual(loss, small), small, rtol=1e-6)     # an inlier costs what it did
    z, h = (r / 2.5) ** 2, 1e-6          # rho'(z) by central differences of rho
    slope = (rho(kind, z + h) - rho(kind, np.maximum(z - h, 0))) / (z + h - np.maximum(z - h, 0))
    kink = (kind == "huber") & (np.abs(z - 1) < 2 * h)
    np.testing.assert_allclose(weights(loss, r)[~kink], slope[~kink], rtol=1e-6, atol=1e-9)
    step = 1e-6                          # dr'/dr by central differences of r'
    derivative = (robust_residual(loss, r + step) - robust_residual(loss, r - step)) / (2 * step)
    np.testing.assert_allclose(residual_slope(loss, r), derivative, rtol=1e-7, atol=1e-9)
    assert residual_slope(loss, np.zeros(1))[0] == 1.0


def test_the_closed_forms():
    z = np.array([0.0, 0.5, 1.0, 4.0, 100.0])
    np.testing.assert_allclose(rho("huber", z), [0, 0.5, 1, 3, 19], rtol=1e-15)
    np.testing.assert_allclose(rho("soft_l1", z), 2 * (np.sqrt(1 + z) - 1), rtol=1e-15)
    np.testing.assert_allclose(rho("cauchy", z), np.log(1 + z), rtol=1e-15)


@pytest.fixture(scope="module")
def wild(tmp_path_factory, native_fmu_path):
    path = tmp_path_factory.mktemp("telemetry") / "wild.csv"
    cells = generator.main(generator.SEED, path, wild=(0.02, 10.0, 30.0))
    return path, {(line, CHANNEL[column]) for line, column in cells}


def test_soft_l1_fits_through_wild_points_and_lists_them(wild, tmp_path):
    data, injected = wild
    assert len(injected) >= 5
    plain = trajmatch.optimise(_scenario(tmp_path, data), tmp_path / "plain")
    robust = trajmatch.optimise(_scenario(tmp_path, data, {"kind": "soft_l1", "scale_sigma": 3}), tmp_path / "soft")
    truth = generator.TRUTH

    def worst(fit):
        return max(abs(fit.parameters[k] - truth[k]) / fit.crlb[k] for k in truth)
    assert worst(plain) > 3.0 and plain.summary["fit_quality"]["warning"]
    assert worst(robust) < 1.0
    assert str(robust.status) == "converged"
    quality = robust.summary["fit_quality"]
    assert quality["warning"] is None and quality["outliers_excluded"] == len(injected)
    assert quality["samples"] == plain.summary["fit_quality"]["samples"] - len(injected)
    for fit in (plain, robust):
        found = fit.summary["outliers"]["flight"]
        assert {(o["line"], o["channel"]) for o in found["listed"]} == injected == \
            {(o["line"], o["channel"]) for o in found["listed"] if abs(o["residual_sigma"]) > 9}
    for folder in ("plain", "soft"):          # result.json says it in the schema's terms
        jsonschema.validate(json.loads((tmp_path / folder / "result.json").read_text()),
                            json.loads((ROOT / "docs" / "result.schema.json").read_text()))
    weights_given = [o["weight"] for o in robust.summary["outliers"]["flight"]["listed"]]
    assert max(weights_given) < 0.3 and set(o["weight"] for o in plain.summary["outliers"]["flight"]["listed"]) == {1.0}


def test_a_robust_loss_keeps_forward_differences_and_bad_losses_are_named(tmp_path):
    """The Jacobian differences the plain residual and carries it through the loss by the chain
    rule (Evaluation.chained), so a robust loss needs no central differences."""
    data = ROOT / "models" / "telemetry" / "synthetic_flight.csv"
    assert load_scenario(_scenario(tmp_path, data, "huber")).optimization.jacobian == "forward"
    assert load_scenario(_scenario(tmp_path, data)).optimization.jacobian == "forward"
    reference = load_scenario(_scenario(tmp_path, data, "cauchy")).experiments[0].reference
    assert reference.loss == Loss("cauchy", 3.0)
    with pytest.raises(InputError, match=r"reference.loss.kind: .*'l2'"):
        load_scenario(_scenario(tmp_path, data, "l2"))
    with pytest.raises(InputError, match=r"reference.loss.scale_sigma: 0.01 must be between 0.1 and 100"):
        load_scenario(_scenario(tmp_path, data, {"kind": "huber", "scale_sigma": 0.01}))


def test_a_stack_differences_each_experiments_plain_residual_and_chains_its_loss():
    """stack (matching.experiments): a robust experiment beside a plain one gives the plain residuals
    (sqrt(w) r_e) to difference and dr'/dr (1 for the plain one) to carry them to r'."""
    from types import SimpleNamespace

    from orchestrator.matching.evaluation import Evaluation
    from orchestrator.matching.experiments import stack

    loss, r = Loss("soft_l1", 3.0), np.array([0.5, -12.0, 40.0])
    robust = Evaluation({}, True, 1.0, (0.0,), 0.0, (0.0,), "", robust_residual(loss, r), np.zeros(3, dtype=np.int16),
                        r, residual_slope(loss, r))
    plain = Evaluation({}, True, 1.0, (0.0,), 0.0, (0.0,), "", np.array([2.0, -1.0]), np.zeros(2, dtype=np.int16))
    both = stack({}, [(SimpleNamespace(name="a", weight=4.0), robust), (SimpleNamespace(name="b", weight=1.0), plain)])
    np.testing.assert_array_equal(both.differenced, [1.0, -24.0, 80.0, 2.0, -1.0])
    np.testing.assert_array_equal(both.chained(np.ones((5, 1)))[:, 0], [*residual_slope(loss, r), 1.0, 1.0])
    np.testing.assert_array_equal(both.residual, np.concatenate([2.0 * robust.residual, plain.residual]))
    assert plain.differenced is plain.residual and plain.chained(np.ones((2, 1))).shape == (2, 1)
