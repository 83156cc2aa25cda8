"""Shared fixtures: the built FMU, a fresh-interpreter FMU probe, a scenario copy, a local Dask cluster."""

import tests.blas_setting  # noqa: F401  (first, before numpy: one BLAS thread in the test process)

# isort: split

import json
import logging
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def shipped_scenario(name: str, folder: Path, fmu: Path | None = None, replace: dict[str, str] | None = None) -> Path:
    """models/scenarios/NAME copied into `folder` with absolute paths, flown by `fmu` (None: its own),
    `replace` applied (each must be there)."""
    models = ROOT / "models"
    text = (models / "scenarios" / name).read_text()
    text = text.replace("../vehicles/", f"{models}/vehicles/").replace("../telemetry/", f"{models}/telemetry/")
    if fmu is not None:
        text = re.sub(r"^  fmu: .*$", f"  fmu: {fmu}", text, count=1, flags=re.M)
    for old, new in (replace or {}).items():
        assert old in text, old
        text = text.replace(old, new)
    path = folder / name
    path.write_text(text)
    return path
PROBE = ROOT / "tests" / "fmu" / "probe.py"
SIMULATE = ("import json, sys, fmpy\n"
            "r = fmpy.simulate_fmu(sys.argv[1], **json.loads(sys.argv[2]))\n"
            "print(json.dumps({name: r[name].tolist() for name in r.dtype.names}))")


def simulated_in_fresh_interpreter(fmu: Path, **options) -> dict:
    """fmpy.simulate_fmu(fmu, **options) in a fresh interpreter (a pythonfmu FMU must not meet this
    process's rv6dof): {column: array} of its result, time included."""
    import numpy as np

    done = subprocess.run([sys.executable, "-c", SIMULATE, str(fmu), json.dumps(options)], capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    return {name: np.array(values) for name, values in json.loads(done.stdout.splitlines()[-1]).items()}


@pytest.fixture(scope="session")
def fmu_path() -> Path:
    """build/RV6DOF.fmu, rebuilt first if its sources changed."""
    from orchestrator.builds.products import VEHICLE, ensure

    return ensure(VEHICLE).path


@pytest.fixture(scope="session")
def native_fmu_path() -> Path:
    """build/RV6DOF_native.fmu, rebuilt first if its sources changed."""
    from orchestrator.builds.products import NATIVE_VEHICLE, ensure

    return ensure(NATIVE_VEHICLE).path


@pytest.fixture(scope="session")
def loop_library() -> Path:
    """build/trajmatch_stepper.so (the master's compiled loop), rebuilt first if its source changed."""
    from orchestrator.builds.products import STEPPER, ensure
    from orchestrator.fmi.loop import load_loop_library

    path = ensure(STEPPER).path
    assert load_loop_library() is not None, f"{path} does not load"
    return path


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


EXAMPLE = ROOT / "models" / "scenarios" / "example.yaml"
AERO_SCALES = ("C_A_scale", "C_N_scale", "C_m_scale")


@pytest.fixture(scope="session")
def scenario_file(tmp_path_factory, native_fmu_path) -> Path:
    """example.yaml with absolute paths and its own copy of its (native) FMU; its
    aero-scale dispersions dropped while the FMU lacks them."""
    from orchestrator.fmi.model_description import variable_names

    folder = tmp_path_factory.mktemp("scenario")
    fmu = folder / native_fmu_path.name    # a copy: a rebuild of build/ during the run changes nothing
    shutil.copyfile(native_fmu_path, fmu)
    text = EXAMPLE.read_text()
    text = text.replace("../vehicles/", f"{ROOT / 'models' / 'vehicles'}/")
    text = re.sub(r"^  fmu: .*$", f"  fmu: {fmu}", text, count=1, flags=re.M)
    missing = [name for name in AERO_SCALES if name not in variable_names(fmu)]
    for name in missing:
        text = re.sub(rf"^\s+{name}:.*\n", "", text, flags=re.M)
    path = folder / "example.yaml"
    path.write_text(text)
    return path


@pytest.fixture(scope="session")
def example_optimum(tmp_path_factory, scenario_file) -> Path:
    """The run folder of `trajmatch optimize` on the example (shared by the output-file tests)."""
    from orchestrator.cli import main

    out = tmp_path_factory.mktemp("optimum") / "example"
    assert main(["optimize", str(scenario_file), "-o", str(out), "--quiet"]) == 0
    return out


@pytest.fixture(scope="session")
def scenario(scenario_file):
    from orchestrator.config.scenario import load_scenario

    return load_scenario(scenario_file)


@pytest.fixture(scope="module")
def cluster():
    """A real two-worker local cluster on loopback (processes, one thread each)."""
    import dask
    from distributed import LocalCluster

    with dask.config.set({"distributed.worker.profile.enabled": False}):
        cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                               dashboard_address=None, silence_logs=logging.ERROR)
    yield cluster
    cluster.close()
