"""Noise estimated from the fit (issue "flight-test grade estimation", item 3): a file reference's
channel with `sigma: estimate` gets its sigma by the output-error relaxation (fit, then sigma^2 the
mean squared residual, until no sigma moves by more than 1e-3). Before, a sigma had to be stated.

On the shipped synthetic telemetry (noise 0.5 m/s and 0.05 deg/s) with every sigma estimated: each
sigma within 10 % of the truth, each parameter within 3 Cramer-Rao bounds of the truth, and at the
end sum (r / sigma)^2 = N, the relaxation's fixed point.
"""

import json
import sys

import jsonschema
import numpy as np
import pytest
import yaml

import trajmatch
from orchestrator.config.scenario import load_scenario
from tests.conftest import ROOT

sys.path.insert(0, str(ROOT / "scripts"))
import make_synthetic_telemetry as generator  # noqa: E402

SCENARIO = ROOT / "models" / "scenarios" / "telemetry.yaml"
TRUE_SIGMA = {output: sigma for _column, (output, _unit, _factor, sigma) in generator.COLUMNS.items()}


def _scenario(tmp_path, estimated) -> str:
    text = SCENARIO.read_text().replace("../vehicles/", f"{ROOT}/models/vehicles/")
    data = yaml.safe_load(text.replace("../telemetry/", f"{ROOT}/models/telemetry/"))
    for output, channel in data["experiments"][0]["reference"]["channels"].items():
        if output in estimated:
            channel["sigma"] = "estimate"
    path = tmp_path / f"estimated_{'_'.join(estimated)}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return str(path)


def test_every_sigma_estimated_from_the_fit(tmp_path, native_fmu_path, monkeypatch):
    import orchestrator.studies.fit as fit_module

    information, bounds_at = fit_module.information, []

    def counted(scenario, experiments, space, design, *args, **kwargs):
        bounds_at.append(dict(design))
        return information(scenario, experiments, space, design, *args, **kwargs)

    monkeypatch.setattr(fit_module, "information", counted)
    fit = trajmatch.optimise(_scenario(tmp_path, TRUE_SIGMA), tmp_path / "fit")
    record = fit.summary["noise_estimate"]
    # the bounds once, at the last pass's fit: the passes before it keep only their sigmas
    assert len(bounds_at) == 1 and {k: bounds_at[0][k] for k in fit.parameters} == dict(fit.parameters)
    assert record["converged"] and len(record["passes"]) >= 2
    assert record["passes"][-1]["change"] <= 1e-3
    for output, sigma in TRUE_SIGMA.items():
        assert abs(record["sigmas"]["flight"][output]["sigma"] / sigma - 1) < 0.10, output
    assert str(fit.status) == "converged"
    assert fit.summary["fit_quality"] is None          # the noise comes from these very residuals
    used = int(load_scenario(SCENARIO).experiments[0].reference.mask().sum())
    assert fit.J == pytest.approx(used, rel=2e-3)       # sum (r / sigma)^2 = N at the fixed point
    errors = {k: abs(fit.parameters[k] - v) / fit.crlb[k] for k, v in generator.TRUTH.items()}
    assert max(errors.values()) < 3.0, errors
    noise = fit.summary["cramer_rao"]["noise"]["flight"]
    assert {source for _sigma, source in noise.values()} == {"estimated"}
    jsonschema.validate(json.loads((tmp_path / "fit" / "result.json").read_text()),
                        json.loads((ROOT / "docs" / "result.schema.json").read_text()))


def test_a_stated_sigma_stays_as_stated(tmp_path, native_fmu_path):
    fit = trajmatch.optimise(_scenario(tmp_path, ["q"]), tmp_path / "fit")
    record = fit.summary["noise_estimate"]
    assert set(record["sigmas"]["flight"]) == {"q"}
    noise = fit.summary["cramer_rao"]["noise"]["flight"]
    assert tuple(noise["u"]) == (pytest.approx(0.5), "file")
    assert tuple(noise["q"])[1] == "estimated"
    assert abs(record["sigmas"]["flight"]["q"]["sigma"] / 0.05 - 1) < 0.10


def test_the_first_guess_is_the_robust_spread_of_third_differences():
    """Within 2x of the true sigma on every channel of the shipped flight; the successive
    differences it replaced were 34x the truth on v and 22x on w (the coning between samples)."""
    from orchestrator.config.experiments import first_noise_guess

    reference = load_scenario(SCENARIO).experiments[0].reference
    for j, channel in enumerate(reference.channels):
        true = TRUE_SIGMA[channel.output] * (np.pi / 180 if channel.unit == "deg/s" else 1.0)
        assert 0.5 < first_noise_guess(reference, j) / true < 2.0, channel.output