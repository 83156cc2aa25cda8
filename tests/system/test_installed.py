"""A non-editable install (issue 21): the wheel built from the sources, installed into a fresh
virtual environment outside the repository without the optional extras, builds its FMU and
runs the example, from the command line and from the Python API. Offline: the wheel is built
with this environment's setuptools (--no-build-isolation) and the new environment reads its
dependencies (numpy, fmpy, ...) from this one through a .pth line naming a folder of links to
this environment's packages, the extras' (dask, distributed, ziglang) left out, so only
trajmatch itself is installed fresh."""

import json
import os
import re
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from email.parser import Parser
from pathlib import Path

import pytest

from orchestrator import __version__
from tests.conftest import ROOT

COPY_IGNORING = shutil.ignore_patterns(".venv", "build", "runs", ".git", "__pycache__", "*.egg-info",
                                       ".pytest_cache", "dask-worker-space", "tests")
EXTRAS_ONLY = re.compile(r"(dask|distributed|ziglang)([-_.].*)?$", re.I)
"""The optional extras' distributions (docs/install.md), left out of the installed environment."""
NOT_DEPENDENCIES = re.compile(r"(trajmatch.*|__editable__.*|.*\.pth)$", re.I)
"""This checkout's editable install and the start-up hooks of this environment."""


def _run(*command, **options) -> subprocess.CompletedProcess:
    result = subprocess.run([str(c) for c in command], capture_output=True, text=True, timeout=600, **options)
    assert result.returncode == 0, f"{command}:\n{result.stdout[-3000:]}\n{result.stderr[-3000:]}"
    return result


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    """The wheel built from a copy of the sources (no tests, no build outputs)."""
    tmp_path = tmp_path_factory.mktemp("wheel")
    source = tmp_path / "source"
    shutil.copytree(ROOT, source, ignore=COPY_IGNORING)
    _run(sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "--no-index",
         "-w", tmp_path / "wheels", source)
    shutil.rmtree(source)
    return next((tmp_path / "wheels").glob("trajmatch-*.whl"))


def _dist_info(wheel: Path, name: str) -> str:
    with zipfile.ZipFile(wheel) as archive:
        return archive.read(next(n for n in archive.namelist() if n.endswith(f".dist-info/{name}"))).decode()


def test_the_wheel_states_the_one_version_the_license_and_no_extra_as_a_requirement(wheel):
    metadata = Parser().parsestr(_dist_info(wheel, "METADATA"))
    assert metadata["Version"] == __version__
    assert metadata["Requires-Python"] == ">=3.11"
    assert metadata["License-Expression"] == "MIT" and metadata.get_all("License-File") == ["LICENSE"]
    assert "Copyright (c) 2026 the trajmatch developers" in _dist_info(wheel, "licenses/LICENSE")
    requirements = metadata.get_all("Requires-Dist")
    assert {"fmpy>=0.3.32", "pythonfmu>=0.7.0"} <= set(requirements)
    unconditional = [r for r in requirements if "extra ==" not in r]
    assert not [r for r in unconditional if EXTRAS_ONLY.match(r)], unconditional
    assert {"dask", "macos", "parquet", "hdf5"} <= set(metadata.get_all("Provides-Extra"))


@pytest.mark.xfail(strict=True, reason="the wheel installs orchestrator/ and rv6dof/ as top-level packages; "
                   "moving them under trajmatch renames every import (docs/install.md, 'Import names')")
def test_the_wheel_claims_no_import_name_but_trajmatch(wheel):
    record = [line.split(",")[0] for line in _dist_info(wheel, "RECORD").splitlines() if line]
    top = {path.split("/")[0].removesuffix(".py") for path in record if ".dist-info/" not in path}
    assert top == {"trajmatch"}


def _dependencies_without_extras(folder: Path) -> Path:
    """A folder of links to this environment's packages, the extras' and trajmatch's left out."""
    folder.mkdir()
    for entry in Path(sysconfig.get_paths()["purelib"]).iterdir():
        if not EXTRAS_ONLY.match(entry.name) and not NOT_DEPENDENCIES.match(entry.name):
            (folder / entry.name).symlink_to(entry)
    return folder


@pytest.mark.slow
def test_a_wheel_installed_outside_the_repository_builds_its_fmu_and_runs_the_example(wheel, tmp_path):
    venv = tmp_path / "venv"
    _run(sys.executable, "-m", "venv", "--without-pip", venv)
    python = venv / "bin" / "python"
    site = _run(python, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])").stdout.strip()
    with open(os.path.join(site, "trajmatch_test_dependencies.pth"), "w") as pth:
        pth.write(f"{_dependencies_without_extras(tmp_path / 'dependencies')}\n")   # numpy, fmpy, ... after site
    _run(sys.executable, "-m", "pip", "--python", python, "install", "--no-deps", "--no-index", wheel)
    work = tmp_path / "work"
    work.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "TRAJMATCH_BUILD_DIR")}
    env.update(TRAJMATCH_BUILD_DIR=str(tmp_path / "fmus"), HOME=str(tmp_path / "home"))
    missing = _run(python, "-c", "from importlib.util import find_spec as f; import numpy, fmpy; "
                   "print(f('dask'), f('distributed'), f('ziglang'))", cwd=work, env=env).stdout.split()
    assert missing == ["None"] * 3                      # the extras are not installed here
    where = _run(python, "-c", "import orchestrator, rv6dof, trajmatch; print(orchestrator.__file__); "
                 "print(rv6dof.__file__); print(trajmatch.EXAMPLE_SCENARIO)", cwd=work, env=env).stdout.split()
    assert all(path.startswith(site) for path in where), where
    example = where[2]

    trajmatch = venv / "bin" / "trajmatch"
    assert _run(trajmatch, "--version", cwd=work, env=env).stdout.strip().startswith("trajmatch ")
    _run(trajmatch, "optimise", example, "-o", "example", "--quiet", cwd=work, env=env)
    result = json.loads((work / "example" / "result.json").read_text())
    assert result["fmu_kind"] == "native" and result["status"] in ("converged", "stopped")
    assert result["J"] <= 5.213e5                      # the example's least-squares optimum, as in the repository
    assert result["fmu"] == str(tmp_path / "fmus" / "RV6DOF_native.fmu")
    assert (work / "example" / "report.html").stat().st_size > 100_000
    optimum = {k: result["parameters"][k] for k in ("m", "x_cm", "Ixx", "I")}   # the API flies the same J
    api = _run(python, "-c", "import trajmatch; r = trajmatch.simulate(trajmatch.EXAMPLE_SCENARIO, "
               f"{optimum!r}); print(r.ok, r.J)", cwd=work, env=env).stdout.split()
    assert api[0] == "True" and float(api[1]) == pytest.approx(result["J"], rel=1e-12)
    dask = subprocess.run([trajmatch, "surface", example, "--x", "Ixx", "--y", "I", "--grid", "3x3", "--engine",
                           "dask", "-o", "surface"], capture_output=True, text=True, timeout=600, cwd=work, env=env)
    assert dask.returncode == 2 and "pip install 'trajmatch[dask]'" in dask.stderr, dask.stderr
    assert "Traceback" not in dask.stderr
