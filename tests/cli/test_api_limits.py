"""The stated limits hold for the API as for the CLI (issue "reliability round 4", item 9): one
check (orchestrator.limits.option_problems) refuses a bad run option with InputError naming
the argument, before the scenario is loaded or anything is flown, and the CLI says the same."""

import time

import numpy as np
import pytest

import trajmatch
from orchestrator import limits
from orchestrator.cli import main

TOO_MANY_WORKERS = 10**5
CASES = [
    # API function, keyword, its value, the CLI's command and text for it (None: no CLI twin), the words after the name
    ("optimise", "multistart", -5, "optimize", "-5", " -5: must be >= 0"),
    ("optimise", "multistart", 10**7, "optimize", str(10**7), f" {10**7}: must be <= 1,000 (the stated limit)"),
    ("optimise", "multistart", 1.5, None, None, " 1.5: must be a whole number"),
    ("optimise", "workers", 0, "optimize", "0", " 0: must be >= 1"),
    ("optimise", "workers", TOO_MANY_WORKERS, "optimize", str(TOO_MANY_WORKERS),
     f" {TOO_MANY_WORKERS}: must be <= {limits.max_workers():,} (the stated limit)"),
    ("optimise", "workers", "2", None, None, " '2': must be a whole number"),
    ("optimise", "seed", -1, "optimize", "-1", " -1: must be >= 0"),
    ("optimise", "seed", True, None, None, " True: must be a whole number"),
    ("surface", "grid", (100000, 100000), "surface", "100000x100000",
     " 100000x100000: 10,000,000,000 points, more than the limit of 10,000,000"),
    ("surface", "grid", (1, 1), "surface", "1x1", " 1x1: needs at least 2 points along each axis"),
    ("surface", "grid", (1, "a"), None, None, " (1, 'a'): must be two whole numbers NX, NY"),
    ("surface", "grid", 41, None, None, " 41: must be two whole numbers NX, NY"),
    ("surface", "cut_points", 1, "surface", "1", " 1: 0 (no cuts) or at least 2"),
    ("surface", "cut_points", -5, "surface", "-5", " -5: must be >= 0"),
    ("surface", "cut_points", 10**9, "surface", str(10**9), f" {10**9}: must be <= 10,000 (the stated limit)"),
    ("surface", "workers", 0, "surface", "0", " 0: must be >= 1"),
    ("robustness", "samples", 0, "robustness", "0", " 0: must be >= 1"),
    ("robustness", "samples", 10**9, "robustness", str(10**9), f" {10**9}: must be <= 10,000,000 (the stated limit)"),
    ("robustness", "seed", -1, "robustness", "-1", " -1: must be >= 0"),
    ("robustness", "workers", TOO_MANY_WORKERS, "robustness", str(TOO_MANY_WORKERS),
     f" {TOO_MANY_WORKERS}: must be <= {limits.max_workers():,} (the stated limit)"),
]
CLI_CASES = [c for c in CASES if c[3]]


def _id(case) -> str:
    return f"{case[0]}-{case[1]}={case[2]!r}"


@pytest.fixture
def no_run(monkeypatch):
    """The jobs and the surface's planning fail at once: a missing check fails here, not by
    flying 10^7 starts or starting a cluster of 10^5 workers."""

    def started(*args, **kwargs):
        raise AssertionError("the run started")

    monkeypatch.setattr("orchestrator.jobs.optimize_job", started)
    monkeypatch.setattr("orchestrator.studies.surface.plan_surface", started)
    monkeypatch.setattr("orchestrator.studies.robustness.robustness_job", started)


@pytest.mark.parametrize("case", CASES, ids=_id)
def test_a_bad_run_option_is_refused_by_the_api_at_once(scenario_file, tmp_path, no_run, case):
    function, keyword, value, _command, _text, words = case
    out = tmp_path / "out"
    started = time.monotonic()
    with pytest.raises(trajmatch.InputError) as raised:
        getattr(trajmatch, function)(scenario_file, out, **{keyword: value})
    assert time.monotonic() - started < 2         # no FMU flown, no cluster started
    assert str(raised.value) == f"{function}(): {keyword}{words}"
    assert not out.exists() and list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("case", CLI_CASES, ids=_id)
def test_the_cli_refuses_the_same_value_with_the_same_words(scenario_file, tmp_path, capsys, case):
    _function, keyword, _value, command, text, words = case
    out = tmp_path / "out"
    option = "--" + keyword.replace("_", "-")
    assert main([command, str(scenario_file), "-o", str(out), option, text]) == 2
    assert f"command line: {option}{words}" in capsys.readouterr().err
    assert not out.exists()


def test_the_scenario_workers_are_checked_by_the_api_too(scenario_file, tmp_path, no_run):
    text = scenario_file.read_text()
    assert "\n  workers: 1 " in text
    path = tmp_path / "workers.yaml"
    path.write_text(text.replace("\n  workers: 1 ", f"\n  workers: {TOO_MANY_WORKERS} ", 1))
    with pytest.raises(trajmatch.InputError, match=f"workers.yaml: optimization.workers {TOO_MANY_WORKERS}: "
                                                   "must be <= "):
        trajmatch.optimise(path, tmp_path / "out")
    assert not (tmp_path / "out").exists()


def test_the_check_takes_numpy_integers_and_spells_options_either_way():
    good = {"workers": np.int64(1), "multistart": np.int32(3), "seed": 0, "grid": (np.int64(3), 5),
            "cut_points": 0, "samples": None}
    assert limits.option_problems(good) == []
    assert limits.option_problems({"cut_points": 1}, limits.flag) == ["--cut-points 1: 0 (no cuts) or at least 2"]


def test_the_api_page_states_the_limits():
    from orchestrator.paths import PROJECT_ROOT

    page = " ".join((PROJECT_ROOT / "docs" / "api.md").read_text().split())
    for value in (f"{limits.WORKERS_PER_CORE} x", f"0 ... {limits.MAX_MULTISTART:,}", f"0 ... {limits.MAX_SEED:,}",
                  f"1 ... {limits.MAX_SAMPLES:,}", f"NX x NY <= {limits.MAX_GRID_POINTS:,}",
                  f"0 or 2 ... {limits.MAX_CUT_POINTS:,}"):
        assert value in page, value
