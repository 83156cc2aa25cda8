"""The API takes every scenario the CLI's optimize takes, checks its arguments as the CLI does,
and its results are read only all the way down (issue "reliability round 4", items 16, 18, 23).

16: `--start similarity` on a scenario with a file reference raised StopIteration (fit_job
    looked for a component reference with next()); now it is bad input in the words of the
    scenario loader's rule for optimization.start, from the CLI and the API.
18: the API's optimise on a scenario with experiments: raised KeyError: '' (it ran optimize_job,
    whose evaluator looks up the objective's reference, which such a scenario leaves empty);
    bad argument types (design, start) were no InputError.
23: result.summary["J_channels"] was the same dict as result.J_channels behind two read-only
    views: a write through the summary changed the field.
"""

import json
import math
import operator
from collections.abc import Mapping
from pathlib import Path
from types import MappingProxyType

import numpy as np
import pytest

import trajmatch
from orchestrator.cli import main
from orchestrator.config.scenario import load_scenario
from tests.conftest import ROOT, shipped_scenario

MODELS = ROOT / "models"
THREE_FREE = ("m", "x_cm", "Ixx", "I", "C_A_scale")


shipped = shipped_scenario


@pytest.fixture(scope="module")
def scenarios(tmp_path_factory, native_fmu_path) -> dict[str, Path]:
    folder = tmp_path_factory.mktemp("scenarios")
    return {"telemetry": shipped("telemetry.yaml", folder, native_fmu_path),
            "three_entries": shipped("three_entries.yaml", folder, native_fmu_path)}


@pytest.fixture(scope="module")
def fits(scenarios, tmp_path_factory) -> dict:
    """The API's optimise on each shipped scenario with experiments:, and the CLI's on the same."""
    root = tmp_path_factory.mktemp("fits")
    done = {}
    for name, path in scenarios.items():
        api = trajmatch.optimise(path, root / f"{name}-api")
        assert main(["optimize", str(path), "-o", str(root / f"{name}-cli"), "--quiet"]) == 0
        done[name] = (api, json.loads((root / f"{name}-cli" / "result.json").read_text()))
    return done


# item 16: --start similarity with a file reference

def _loader_words(path: Path, tmp_path: Path) -> str:
    """The scenario loader's reason for `optimization.start: similarity` in this scenario."""
    text = path.read_text()
    assert "  start: box_centre" in text
    similar = tmp_path / "similar.yaml"
    similar.write_text(text.replace("  start: box_centre", "  start: similarity"))
    with pytest.raises(trajmatch.InputError) as raised:
        load_scenario(similar)
    words = [p for p in raised.value.problems if p.startswith("optimization.start: ")]
    assert len(words) == 1, raised.value.problems
    return words[0].removeprefix("optimization.start: ")


def test_start_similarity_with_a_file_reference_is_bad_input_in_the_loaders_words(scenarios, tmp_path, capsys):
    reason = _loader_words(scenarios["telemetry"], tmp_path)
    out = tmp_path / "out"
    assert main(["optimize", str(scenarios["telemetry"]), "--start", "similarity", "-o", str(out)]) == 2
    error = capsys.readouterr().err
    assert f"command line: --start: {reason}\n" in error, error
    assert "Traceback" not in error and "StopIteration" not in error
    assert list(tmp_path.iterdir()) == [tmp_path / "similar.yaml"]      # no folder, no staging


def test_the_apis_start_similarity_is_checked_by_the_same_rule(scenarios, tmp_path):
    reason = _loader_words(scenarios["telemetry"], tmp_path)
    with pytest.raises(trajmatch.InputError) as raised:
        trajmatch.optimise(scenarios["telemetry"], tmp_path / "out", start="similarity")
    assert str(raised.value) == f"optimise(): start: {reason}"
    assert not (tmp_path / "out").exists() and not list(tmp_path.glob(".out*"))


def test_start_similarity_with_component_references_starts_the_fit(fits):
    """three_entries.yaml starts from the similarity guess of its first experiment (its
    optimization.start), from the API as from the CLI."""
    api, cli = fits["three_entries"]
    assert api.summary["local_optima"][0]["start"] == cli["local_optima"][0]["start"] == "similarity"


# item 18: the API's optimise takes every scenario the CLI's does

@pytest.mark.parametrize("name", ["telemetry", "three_entries"])
def test_the_api_fits_a_scenario_with_experiments_as_the_cli_does(fits, scenarios, name):
    api, cli = fits[name]
    scenario = load_scenario(scenarios[name])
    assert isinstance(api, trajmatch.OptimisationResult)
    assert api.status == cli["status"] and api.status in ("converged", "stopped"), api.message
    assert dict(api.parameters) == cli["parameters"] and tuple(api.parameters) == THREE_FREE
    assert api.J == cli["J"] and api.J_initial == cli["J_start"] and api.iterations == cli["iterations"]
    assert dict(api.initial_guess) == cli["initial_guess"]
    names = [e.name for e in scenario.experiments]
    assert list(api.experiments) == names
    assert api.J == pytest.approx(sum(e.weight * api.experiments[e.name]["J"] for e in scenario.experiments),
                                  rel=1e-12)
    assert dict(api.crlb) == cli["cramer_rao"]["bounds"]["all"] and tuple(api.crlb) == THREE_FREE
    for n in names:
        assert dict(api.experiments[n]["crlb"]) == cli["cramer_rao"]["bounds"][n]
        assert api.experiments[n]["J"] == cli["experiments"][n]["J"]
    assert all(0 < bound < math.inf for bound in api.crlb.values())
    assert api.epsilon == max(e["epsilon"] for e in api.experiments.values()) == cli["epsilon"]
    assert dict(api.J_channels) == cli["J_channels"] and dict(api.epsilon_channels) == cli["epsilon_channels"]
    assert (api.out / "result.json").is_file()


def test_the_single_experiment_result_is_a_list_of_one(example_optimum):
    """The same fields for the short form, flown as its one experiment: crlb from its
    identifiability report, equal (1e-12) to the one experiment's Cramer-Rao bounds, which come
    from the same flights; J_initial at the similarity guess."""
    from orchestrator.api import _frozen, _optimisation_result

    summary = json.loads((example_optimum / "result.json").read_text())
    result = _optimisation_result(_frozen(summary), example_optimum)
    assert dict(result.crlb) == summary["identifiability"]["crlb"] and list(result.experiments) == ["experiment"]
    one = result.experiments["experiment"]
    assert one["J"] == pytest.approx(summary["J"], rel=1e-12) and one["weight"] == 1.0
    assert dict(one["crlb"]) == pytest.approx(dict(result.crlb), rel=1e-12)
    assert summary["cramer_rao"]["trajectories"] == 2 * len(result.crlb) + 1
    assert summary["evaluations_total"] == summary["evaluations"] + 2 * len(result.crlb)   # its flights reused
    assert result.J_initial == summary["J_initial"]


BAD_DESIGNS = [
    ({"m": "10"}, "design m: '10' must be a finite number (SI)"),
    ({"m": True}, "design m: True must be a finite number (SI)"),
    ({"x_cm": math.nan}, "design x_cm: nan must be a finite number (SI)"),
    ({"x_cm": None}, "design x_cm: None must be a finite number (SI)"),
    ({"mass": 10.0}, "design mass: 'mass' is not one of m, x_cm, Ixx, I"),
    ({3: 10.0}, "design 3: must be a parameter's name (a string)"),
    ([("m", 10.0)], "design [('m', 10.0)]: must be a mapping {parameter: value (SI)}"),
    ("m=10", "design 'm=10': must be a mapping {parameter: value (SI)}"),
]


@pytest.mark.parametrize("function", ["simulate", "identify", "robustness"])
@pytest.mark.parametrize("design, words", BAD_DESIGNS, ids=[repr(d) for d, _w in BAD_DESIGNS])
def test_a_bad_design_argument_is_input_error_naming_it(scenario_file, tmp_path, monkeypatch, function,
                                                        design, words):
    def started(*args, **kwargs):
        raise AssertionError("the run started")

    for job in ("simulate_job", "identify_job", "scenario_fmu"):
        monkeypatch.setattr(f"orchestrator.jobs.{job}", started)
    monkeypatch.setattr("orchestrator.studies.robustness.robustness_job", started)
    with pytest.raises(trajmatch.InputError) as raised:
        getattr(trajmatch, function)(scenario_file, design=design, **({"out": tmp_path / "o"}
                                                                       if function == "robustness" else {}))
    assert str(raised.value).startswith(f"design: {words}"), str(raised.value)
    assert list(tmp_path.iterdir()) == []


def test_a_design_takes_what_set_takes_and_numpy_numbers(scenario_file):
    from orchestrator.api import _design

    scenario = load_scenario(scenario_file)
    full = _design(scenario, {"m": np.float32(10.0), "x_cm": np.int64(0), "C_A_scale": 1.1})
    assert (full["m"], full["x_cm"], full["C_A_scale"]) == (10.0, 0.0, 1.1)
    assert all(type(full[k]) is float for k in ("m", "x_cm", "C_A_scale"))


@pytest.mark.parametrize("start, words", [
    ("bogus", "start 'bogus': must be similarity or box_centre"),
    (3, "start 3: must be similarity or box_centre"),
    (["similarity"], "start ['similarity']: must be similarity or box_centre"),
    ({"m": 10.0}, "start {'m': 10.0}: must be similarity or box_centre"),
])
def test_a_bad_start_argument_is_input_error_naming_it(scenarios, tmp_path, monkeypatch, start, words):
    def started(*args, **kwargs):
        raise AssertionError("the run started")

    monkeypatch.setattr("orchestrator.jobs.optimize_job", started)
    with pytest.raises(trajmatch.InputError) as raised:
        trajmatch.optimise(scenarios["three_entries"], tmp_path / "out", start=start)
    assert str(raised.value) == f"optimise(): {words}"
    assert list(tmp_path.iterdir()) == []


# item 23: read only all the way down

SCALARS = (str, int, float, bool, type(None), Path, np.generic)
MUTATORS = ("update", "clear", "pop", "popitem", "setdefault", "append", "extend", "insert", "remove",
            "sort", "reverse", "add", "discard", "fill", "put", "resize", "itemset")


def _walk(value, path=()):
    """Every value reachable from `value` with its path."""
    yield path, value
    if isinstance(value, Mapping):
        for key, item in value.items():
            yield from _walk(item, (*path, key))
    elif isinstance(value, (tuple, frozenset)):
        for i, item in enumerate(value):
            yield from _walk(item, (*path, i))


def _plain(value):
    """A comparable copy (repr-able, nan-safe through repr)."""
    if isinstance(value, Mapping):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (tuple, frozenset)):
        return [_plain(v) for v in value]
    return repr(value)


def _snapshot(result) -> dict:
    import dataclasses

    return {f.name: _plain(getattr(result, f.name)) for f in dataclasses.fields(result)}


def _assert_read_only_all_the_way_down(result) -> int:
    """Every container reachable from each field is a read-only view, a tuple or a frozenset and
    every leaf immutable; each write raises TypeError or ValueError and changes no field."""
    import dataclasses

    before = _snapshot(result)
    writes = 0
    for f in dataclasses.fields(result):
        for path, value in _walk(getattr(result, f.name), (f.name,)):
            where = "/".join(map(str, path))
            assert isinstance(value, (MappingProxyType, tuple, frozenset, *SCALARS)) or (
                isinstance(value, np.ndarray) and not value.flags.writeable), (where, type(value))
            attempts = []
            if isinstance(value, MappingProxyType):
                key = next(iter(value), "new")
                attempts += [lambda v=value, k=key: operator.setitem(v, k, "changed"),
                             lambda v=value: operator.setitem(v, "a new key", 0.0),
                             lambda v=value, k=key: operator.delitem(v, k)]
            elif isinstance(value, tuple) and value:
                attempts += [lambda v=value: operator.setitem(v, 0, "changed"),
                             lambda v=value: operator.delitem(v, 0)]
            if not isinstance(value, SCALARS):         # numbers, text and paths are immutable
                attempts += [lambda v=value, m=name: getattr(v, m)(0) for name in MUTATORS if hasattr(value, name)]
            for attempt in attempts:
                with pytest.raises((TypeError, ValueError)):
                    attempt()
                writes += 1
    assert _snapshot(result) == before
    return writes


def test_writing_through_the_summary_changes_no_field(scenario_file, tmp_path):
    """Item 23 as reported: summary["J_channels"] was result.J_channels's own dict."""
    result = trajmatch.simulate(scenario_file, {"x_cm": -0.1}, out=tmp_path / "sim")
    channels, design = dict(result.J_channels), dict(result.design)
    with pytest.raises(TypeError):
        result.summary["J_channels"]["v"] = -1.0
    with pytest.raises(TypeError):
        result.summary["design"]["x_cm"] = 0.0
    with pytest.raises(TypeError):
        result.J_channels["v"] = -1.0
    assert dict(result.J_channels) == channels == dict(result.summary["J_channels"]) and channels["v"] > 0
    assert dict(result.design) == design == dict(result.summary["design"])


def test_writing_through_a_fits_summary_changes_no_field(fits):
    api, _cli = fits["telemetry"]
    channels = dict(api.J_channels)
    for mapping, key in ((api.summary["J_channels"], "u"), (api.summary["parameters"], "m"),
                         (api.experiments["flight"]["J_channels"], "u"), (api.crlb, "m"),
                         (api.summary["cramer_rao"]["bounds"]["all"], "m")):
        with pytest.raises(TypeError):
            mapping[key] = -1.0
    assert dict(api.J_channels) == channels == api.summary["J_channels"]
    assert dict(api.parameters) == dict(api.summary["parameters"])
    assert dict(api.crlb) == dict(api.summary["cramer_rao"]["bounds"]["all"])


@pytest.mark.parametrize("name", ["telemetry", "three_entries"])
def test_a_fit_result_is_read_only_all_the_way_down(fits, name):
    api, _cli = fits[name]
    assert isinstance(api.summary["cramer_rao"]["correlation"], tuple)   # a numpy array in the job
    assert _assert_read_only_all_the_way_down(api) > 100


def test_every_other_result_is_read_only_all_the_way_down(scenario_file, tmp_path):
    scenario = load_scenario(scenario_file)
    design = {"x_cm": -0.1}
    results = [trajmatch.simulate(scenario, design), trajmatch.simulate(scenario, design, out=tmp_path / "sim"),
               trajmatch.identify(scenario, design),
               trajmatch.surface(scenario, tmp_path / "surface", grid=(2, 2), cut_points=0),
               trajmatch.robustness(scenario, tmp_path / "mc", design=design, samples=2, seed=1)]
    for result in results:
        assert _assert_read_only_all_the_way_down(result) > 0, type(result).__name__
    assert isinstance(results[2].summary["identifiability"]["fisher"][0], tuple)   # a matrix: rows of tuples
