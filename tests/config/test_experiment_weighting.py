"""A scenario with experiments: is fitted with the method's raw weights: its normalise and
output_error were read and then silently ignored (the fit's J was the same with and without
them). They are now refused at load, naming the keys, until the fit weighs each experiment's
channels (issue "one problem, one path")."""

import pytest

from orchestrator.config.scenario import load_scenario
from orchestrator.errors import InputError
from tests.conftest import ROOT

THREE = ROOT / "models" / "scenarios" / "three_entries.yaml"
NOISE = "  noise: {u: 1.0, v: 1.0, w: 1.0, q: 1.0e-3, r: 1.0e-3}\n"


@pytest.mark.parametrize("keys, shown", [("  normalise: target_rms\n", "normalise 'target_rms' and cost 'weighted'"),
                                         ("  cost: output_error\n", "normalise 'none' and cost 'output_error'")])
def test_a_weighting_the_fit_does_not_apply_is_refused(tmp_path, keys, shown):
    text = THREE.read_text().replace("../vehicles/", f"{ROOT}/models/vehicles/")
    assert NOISE in text
    path = tmp_path / "weighted.yaml"
    path.write_text(text.replace(NOISE, NOISE + keys))
    with pytest.raises(InputError) as error:
        load_scenario(path)
    assert f"weighted.yaml: objective: {shown}: a scenario with experiments: is fitted with the method's raw " \
           "weights" in str(error.value)
