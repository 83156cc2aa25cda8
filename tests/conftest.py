"""Shared fixtures: the built FMU and a fresh-interpreter FMU probe."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PROBE = ROOT / "tests" / "fmu" / "probe.py"


@pytest.fixture(scope="session")
def fmu_path() -> Path:
    """build/RV6DOF.fmu, rebuilt first if its sources changed."""
    from orchestrator.fmu_build import ensure_fmu

    return ensure_fmu().path


@pytest.fixture(scope="session")
def run_probe(fmu_path):
    """Run a probe program (tests/fmu/probe.py) on the FMU in a fresh interpreter."""

    def run(ops, fmu=None):
        program = json.dumps({"fmu": str(fmu or fmu_path), "ops": ops})
        env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
        done = subprocess.run([sys.executable, str(PROBE)], input=program, capture_output=True,
                              text=True, timeout=600, env=env, cwd=str(ROOT / "tests"))
        assert done.returncode == 0, done.stderr
        return json.loads(done.stdout)

    return run


def in_ci() -> bool:
    """True on CI (CI=true), where a missing optional tool is a failure, not a skip."""
    return os.environ.get("CI", "").lower() == "true"
