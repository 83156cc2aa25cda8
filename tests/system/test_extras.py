"""The optional extras (docs/install.md): without `dask` a command that needs the Dask engine
says which extra and the pip command (exit 2, no traceback) and every other engine runs;
without `macos` the build leaves the macOS binaries out and says how to get them.

Each command runs in a fresh interpreter in which the extra's modules are not found: the
path finder is replaced by one that skips them, so `import dask` and `find_spec("ziglang")`
behave as when they are not installed."""

import os
import subprocess
import sys

import pytest

from orchestrator.builds.package import platforms_of
from tests.conftest import ROOT

NOT_INSTALLED = """import sys
from importlib.machinery import PathFinder

class NotInstalled(PathFinder):
    @classmethod
    def find_spec(cls, name, path=None, target=None):
        return None if name.partition(".")[0] in {hidden!r} else super().find_spec(name, path, target)

sys.meta_path[:] = [NotInstalled if finder is PathFinder else finder for finder in sys.meta_path]
from orchestrator.cli import main
sys.exit(main())
"""
DASK = ("dask", "distributed")
DASK_HINT = "pip install 'trajmatch[dask]'"


def trajmatch_without(hidden, *args, cwd, env=None) -> subprocess.CompletedProcess:
    """`trajmatch ARGS` with the modules `hidden` not installed."""
    return subprocess.run([sys.executable, "-c", NOT_INSTALLED.format(hidden=set(hidden)), *map(str, args)],
                          capture_output=True, text=True, timeout=600, cwd=cwd, env=env)


def assert_names_the_dask_extra(done: subprocess.CompletedProcess, command: str) -> None:
    assert done.returncode == 2, done.stderr
    assert f"trajmatch {command}: bad input:\nenvironment: the Dask engine" in done.stderr
    assert f"needs Dask distributed, which is not installed (dask is missing): {DASK_HINT}" in done.stderr
    assert "Traceback" not in done.stderr


def test_the_hidden_modules_are_not_found(tmp_path):
    program = NOT_INSTALLED.format(hidden=set(DASK)).replace(
        "from orchestrator.cli import main\nsys.exit(main())",
        "from importlib.util import find_spec\nprint(find_spec('dask'), find_spec('distributed'), "
        "find_spec('numpy') is not None)\nimport dask")
    done = subprocess.run([sys.executable, "-c", program], capture_output=True, text=True, timeout=60, cwd=tmp_path)
    assert done.stdout.split() == ["None", "None", "True"]
    assert done.returncode == 1 and "ModuleNotFoundError: No module named 'dask'" in done.stderr


def test_optimize_on_dask_without_dask_names_the_extra(scenario_file, tmp_path):
    done = trajmatch_without(DASK, "optimize", scenario_file, "--engine", "dask", "--workers", 2,
                             "-o", tmp_path / "run", "--quiet", cwd=tmp_path)
    assert_names_the_dask_extra(done, "optimize")
    assert not (tmp_path / "run").exists()


@pytest.mark.parametrize("engine", [("--engine", "dask"), ("--scheduler", "tcp://127.0.0.1:9")])
def test_surface_on_dask_without_dask_names_the_extra(scenario_file, tmp_path, engine):
    done = trajmatch_without(DASK, "surface", scenario_file, "--x", "Ixx", "--y", "I", "--grid", "3x3", *engine,
                             "-o", tmp_path / "surface", cwd=tmp_path)
    assert_names_the_dask_extra(done, "surface")


def test_a_study_of_a_python_fmu_on_auto_without_dask_names_the_extra(scenario_file, fmu_path, tmp_path):
    """auto runs a study whose FMU runs Python on a local Dask cluster (engines.factory)."""
    done = trajmatch_without(DASK, "surface", scenario_file, "--fmu", fmu_path, "--x", "Ixx", "--y", "I",
                             "--grid", "3x3", "-o", tmp_path / "surface", cwd=tmp_path)
    assert_names_the_dask_extra(done, "surface")
    assert "--engine threads|pool" in done.stderr


@pytest.mark.parametrize("engine", [(), ("--serial",), ("--engine", "pool", "--workers", "2")])
def test_without_dask_a_surface_runs_on_threads_serially_and_on_a_pool(scenario_file, loop_library, tmp_path,
                                                                     engine):
    """auto: threads, as the native FMU is flown by the compiled loop (loop_library)."""
    out = tmp_path / "surface"
    done = trajmatch_without(DASK, "surface", scenario_file, "--x", "Ixx", "--y", "I", "--grid", "3x3", *engine,
                             "-o", out, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    points = (out / "points.csv").read_text().splitlines()
    assert len(points) >= 1 + 9                       # a header and at least the grid's 3x3 points


def test_without_dask_optimize_runs_on_threads(scenario_file, loop_library, tmp_path):
    out = tmp_path / "run"
    done = trajmatch_without(DASK, "optimize", scenario_file, "--workers", 2, "-o", out, "--quiet", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert (out / "result.json").is_file()


@pytest.mark.slow
def test_without_ziglang_the_build_leaves_macos_out_and_names_the_extra(tmp_path):
    env = {k: v for k, v in os.environ.items() if not k.startswith("TRAJMATCH_CC_")}
    env.update(TRAJMATCH_BUILD_DIR=str(tmp_path / "build"), ZIG_GLOBAL_CACHE_DIR=str(tmp_path / "zig"))
    done = trajmatch_without(("ziglang",), "build", "-o", tmp_path / "build" / "RV6DOF.fmu",
                             "--native-output", tmp_path / "build" / "RV6DOF_native.fmu",
                             "--thrust-law-output", tmp_path / "build" / "ThrustLaw.fmu", cwd=ROOT, env=env)
    assert done.returncode == 0, done.stderr
    assert ("RV6DOF_native.fmu: binaries for linux64, win64; no darwin64 (pip install 'trajmatch[macos]', "
            "or set TRAJMATCH_CC_X86_64_DARWIN)") in done.stdout
    assert "darwin64" not in platforms_of(tmp_path / "build" / "RV6DOF_native.fmu")
