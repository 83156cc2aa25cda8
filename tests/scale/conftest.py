"""Fixtures of the scale tests: a scenario copy with absolute paths, a real local Dask cluster."""

import logging
import re
import shutil
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "models" / "scenarios" / "example.yaml"
AERO_SCALES = ("C_A_scale", "C_N_scale", "C_m_scale")


def fmu_parameter_names(fmu) -> set[str]:
    from fmpy import read_model_description

    return {v.name for v in read_model_description(str(fmu)).modelVariables}


@pytest.fixture(scope="session")
def scenario_file(tmp_path_factory, fmu_path) -> Path:
    """example.yaml with absolute paths and its own FMU copy; its aero-scale dispersions
    dropped while the FMU lacks them."""
    folder = tmp_path_factory.mktemp("scenario")
    fmu = folder / "RV6DOF.fmu"            # a copy: a rebuild of build/ during the run changes nothing
    shutil.copyfile(fmu_path, fmu)
    text = EXAMPLE.read_text()
    text = text.replace("../vehicles/", f"{ROOT / 'models' / 'vehicles'}/")
    text = text.replace("../../build/RV6DOF.fmu", str(fmu))
    missing = [name for name in AERO_SCALES if name not in fmu_parameter_names(fmu)]
    for name in missing:
        text = re.sub(rf"^\s+{name}:.*\n", "", text, flags=re.M)
    path = folder / "example.yaml"
    path.write_text(text)
    return path


@pytest.fixture(scope="session")
def scenario(scenario_file):
    from orchestrator.config import load_scenario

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
