"""result.json is strict JSON (no bare NaN/Infinity: null, listed under non_finite), names its
channels, and real files from real runs validate against docs/result.schema.json (issue 21)."""

import json
import math

import jsonschema
import pytest

from orchestrator.cli import main
from orchestrator.io.serialise import restore_non_finite, strict, to_json
from rv6dof.frames import STATE_NAMES
from tests.conftest import ROOT

SCHEMA = json.loads((ROOT / "docs" / "result.schema.json").read_text())


def _refuse(constant):
    raise ValueError(f"not strict JSON: {constant}")


def strict_load(path) -> dict:
    """Parse as a strict RFC 8259 parser does: NaN, Infinity and -Infinity are errors."""
    return json.loads(path.read_text(), parse_constant=_refuse)


@pytest.fixture(scope="module")
def runs(tmp_path_factory, scenario_file, example_optimum):
    root = tmp_path_factory.mktemp("results")
    (root / "optimize").symlink_to(example_optimum)
    assert main(["simulate", str(scenario_file), "--set", "x_cm=-0.05", "-o", str(root / "simulate")]) == 0
    assert main(["simulate", str(scenario_file), "--set", "q0=-50", "-o", str(root / "failed")]) == 1
    return root


def test_the_schema_is_a_valid_draft_2020_12_schema():
    jsonschema.Draft202012Validator.check_schema(SCHEMA)


@pytest.mark.parametrize("run", ["optimize", "simulate", "failed"])
def test_real_result_files_are_strict_and_valid(runs, run):
    result = strict_load(runs / run / "result.json")
    jsonschema.Draft202012Validator(SCHEMA).validate(result)
    assert list(result["J_channels"]) == list(STATE_NAMES) == list(result["epsilon_channels"])


def test_a_failed_run_writes_null_and_says_which_values_were_not_finite(runs):
    result = strict_load(runs / "failed" / "result.json")
    assert result["status"] == "failed" and result["J"] is None and result["epsilon"] is None
    assert result["non_finite"]["/J"] == "nan" and result["non_finite"]["/J_channels/v"] == "nan"
    restored = restore_non_finite(result)
    assert math.isnan(restored["J"]) and math.isnan(restored["epsilon_channels"]["q"])


def test_a_finite_run_has_no_marker(runs):
    assert "non_finite" not in strict_load(runs / "optimize" / "result.json")


def test_the_schema_rejects_what_it_must():
    validator = jsonschema.Draft202012Validator(SCHEMA)
    good = strict_load_text(to_json({"status": "ok", "message": "", "J": 1.0, "epsilon": 0.1,
                                     "J_channels": dict.fromkeys(STATE_NAMES, 0.0),
                                     "epsilon_channels": dict.fromkeys(STATE_NAMES, 0.0),
                                     "reference": {"m": 1.0}, "fmu": "f", "fmu_kind": "native",
                                     "fmu_sha256": "0" * 64, "config_sha256": "1" * 64,
                                     "versions": {"trajmatch": "0.1.0"}, "design": {"m": 1.0}, "ok": True,
                                     "a key of a later version": [1, 2]}))
    validator.validate(good)
    for broken in ({**good, "J_channels": [0.0] * 11},                  # the old unnamed arrays
                   {**good, "non_finite": {"J": "nan"}},                 # not a JSON pointer
                   {**good, "status": "fine"},
                   {k: v for k, v in good.items() if k != "ok"}):        # neither simulate nor optimize
        with pytest.raises(jsonschema.ValidationError):
            validator.validate(broken)


def strict_load_text(text: str) -> dict:
    return json.loads(text, parse_constant=_refuse)


def test_strict_replaces_every_non_finite_value_and_round_trips():
    data = {"a": math.inf, "b": [1.0, -math.inf, {"c/d~": math.nan}], "e": 2.0}
    written = strict_load_text(to_json(data))
    assert written["a"] is None and written["b"][1] is None and written["b"][2]["c/d~"] is None
    assert written["non_finite"] == {"/a": "inf", "/b/1": "-inf", "/b/2/c~1d~0": "nan"}
    restored = restore_non_finite(written)
    assert restored["a"] == math.inf and restored["b"][1] == -math.inf and math.isnan(restored["b"][2]["c/d~"])
    assert strict({"x": 1.0}) == {"x": 1.0}
    with pytest.raises(ValueError, match="not an object"):
        strict([math.nan])
