"""The environment variables the CLI reads are checked before a command starts (issue
"reliability round 4", item 32): a bad TRAJMATCH_LOOP or a TRAJMATCH_BUILD_DIR that is not a
folder is bad input (exit 2) naming the variable, not a failed run (exit 1) blaming the output."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

from tests.conftest import EXAMPLE

TRAJMATCH = str(Path(sys.executable).with_name("trajmatch"))


def _trajmatch(variables: dict, *argv: str) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k not in ("TRAJMATCH_LOOP", "TRAJMATCH_BUILD_DIR")}
    return subprocess.run([TRAJMATCH, *argv], capture_output=True, text=True, timeout=60, env={**env, **variables})


def _refused(done: subprocess.CompletedProcess, words: str) -> None:
    assert done.returncode == 2, done.stderr[-2000:]
    assert f"bad input:\nenvironment: {words}" in done.stderr
    assert "Traceback" not in done.stderr and "failed" not in done.stderr


@pytest.mark.parametrize("value", ["fortran", "C++"])
def test_an_unknown_loop_is_bad_input(scenario_file, tmp_path, value):
    out = tmp_path / "out"
    done = _trajmatch({"TRAJMATCH_LOOP": value}, "simulate", str(scenario_file), "-o", str(out))
    _refused(done, f"TRAJMATCH_LOOP = {value!r}: must be one of auto, c, python")
    assert list(tmp_path.iterdir()) == []


def test_a_long_loop_value_is_shortened(scenario_file, tmp_path):
    done = _trajmatch({"TRAJMATCH_LOOP": "x" * 10_000}, "similarity", str(scenario_file))
    _refused(done, "TRAJMATCH_LOOP = 'xxx")
    assert "x...x" in done.stderr and "x': must be one of auto, c, python" in done.stderr
    assert max(len(line) for line in done.stderr.splitlines()) < 200


@pytest.mark.parametrize("value", ["", " Python ", "AUTO", "c"])
def test_the_loop_value_is_read_as_before(monkeypatch, value):
    from orchestrator.fmi.loop import loop_variable_problem

    monkeypatch.setenv("TRAJMATCH_LOOP", value)
    assert loop_variable_problem() is None


@pytest.mark.parametrize("under", ["", "sub"])
def test_a_build_folder_that_is_a_file_is_bad_input(tmp_path, under):
    """The example flies build/'s FMU: it was built into the file, and the failure blamed -o."""
    regular = tmp_path / "regular"
    regular.write_text("not a folder\n")
    build = regular / under if under else regular
    out = tmp_path / "out"
    for argv in (["simulate", str(EXAMPLE), "-o", str(out)], ["build"]):
        done = _trajmatch({"TRAJMATCH_BUILD_DIR": str(build)}, *argv)
        _refused(done, f"TRAJMATCH_BUILD_DIR = {str(build)!r}: is not a folder")
        assert str(out) not in done.stderr
        assert sorted(p.name for p in tmp_path.iterdir()) == ["regular"]
    if under:
        assert f"({regular} is not one)" in done.stderr
