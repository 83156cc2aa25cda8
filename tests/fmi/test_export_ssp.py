"""`trajmatch export-ssp` flown by ecos gives the trajectories of `trajmatch simulate`."""

import json
from pathlib import Path

import numpy as np
import pytest

from orchestrator.cli import main
from orchestrator.io.trajectories import read_trajectories_csv
from tests.fmi import hosts

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "models" / "scenarios" / "example.yaml"
DESIGN = ["--set=x_cm=-0.05", "--set=Ixx=0.7", "--set=I=6.2"]
TOLERANCE = 1e-9
"""Relative to each channel's largest magnitude: same code and steps, so round-off at most."""


@pytest.mark.hosts
def test_exported_experiment_in_ecos_equals_trajmatch_simulate(ecos_api, fmu_path, tmp_path):
    archive = tmp_path / "example.ssp"
    assert main(["export-ssp", str(EXAMPLE), "-o", str(archive)] + DESIGN) == 0
    assert main(["simulate", str(EXAMPLE), "-o", str(tmp_path / "sim")] + DESIGN) == 0
    times, runs = read_trajectories_csv(tmp_path / "sim" / "trajectories.csv")
    result = hosts.fly("ecos-ssp", fmu_path, {"target": {}, "candidate": {}}, tmp_path,
                       steps=len(times) - 1, ssp=str(archive), parameter_set="trajmatch")
    for component in ("target", "candidate"):
        flown = np.array(result["outputs"][component])
        expected = runs[component]
        assert flown.shape == expected.shape
        scale = np.maximum(np.max(np.abs(expected), axis=0), 1e-300)
        assert np.max(np.abs(flown - expected) / scale) <= TOLERANCE, component


def test_export_ssp_takes_the_design_from_a_result(tmp_path, fmu_path):
    result = tmp_path / "result.json"
    result.write_text(json.dumps({"parameters": {"m": 14.0, "x_cm": -0.04, "Ixx": 0.66, "I": 6.1}}))
    archive = tmp_path / "from_result.ssp"
    assert main(["export-ssp", str(EXAMPLE), "--result", str(result), "-o", str(archive)]) == 0
    import zipfile

    with zipfile.ZipFile(archive) as zipped:
        candidate = zipped.read("parameters/candidate.ssv").decode()
    assert 'name="x_cm"' in candidate and 'value="-0.04"' in candidate
