"""The example's target and similarity guess against the stored reference trajectories.

Any change to the physics, the FMU or the master shows here. If a change is
intended, look at it, then rewrite the reference with
scripts/write_reference_trajectories.py.
"""

import math
from pathlib import Path

import numpy as np
import pytest

from orchestrator.builds.products import VEHICLE, source_hash
from orchestrator.cli import main
from orchestrator.io.trajectories import read_trajectories_csv
from rv6dof.frames import STATE_NAMES

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "models" / "scenarios" / "example.yaml"
REFERENCE = ROOT / "tests" / "reference" / "example_trajectories.csv"
RELATIVE_TOLERANCE = 1e-9
"""Per channel, of the channel's largest magnitude: round-off across libm builds, nothing more."""


def _header() -> dict:
    lines = [line[2:].strip() for line in REFERENCE.read_text().splitlines() if line.startswith("# ")]
    return dict(line.split(": ", 1) for line in lines if ": " in line)


def _guess_design() -> dict:
    return {k: float(v) for k, v in (item.split("=") for item in _header()["guess"].split())}


def test_reference_records_its_provenance():
    header = _header()
    assert len(header["fmu_source_hash"]) == 64 and len(header["config_sha256"]) == 64
    assert set(_guess_design()) == {"m", "x_cm", "Ixx", "I"}


@pytest.mark.parametrize("fmu", ["native", "python"])
def test_example_flies_as_the_reference_through_the_cli(tmp_path, fmu_path, native_fmu_path, fmu):
    guess = _guess_design()
    out = tmp_path / "sim"
    args = ["simulate", str(EXAMPLE), "-o", str(out), "--fmu", fmu] + [f"--set={k}={v!r}"
                                                                      for k, v in guess.items()]
    assert main(args) == 0
    times, flown = read_trajectories_csv(out / "trajectories.csv")
    ref_times, reference = read_trajectories_csv(REFERENCE)
    stale = "" if _header()["fmu_source_hash"] == source_hash(VEHICLE) else \
        " (the FMU sources changed since the reference was written)"
    assert len(times) == len(ref_times), f"grid length changed{stale}"
    np.testing.assert_array_equal(times, ref_times)
    for run, ref_run in (("target", "target"), ("candidate", "guess")):
        for i, name in enumerate(STATE_NAMES):
            scale = max(np.max(np.abs(reference[ref_run][:, i])), 1e-300)
            error = np.max(np.abs(flown[run][:, i] - reference[ref_run][:, i])) / scale
            assert error <= RELATIVE_TOLERANCE, f"{run}.{name}: relative error {error:.3g}{stale}"


@pytest.mark.parametrize("fmu", ["native", "python"])
def test_similarity_guess_is_the_referenced_one(tmp_path, capsys, fmu_path, native_fmu_path, fmu):
    assert main(["similarity", str(EXAMPLE), "-o", str(tmp_path / "sim"), "--fmu", fmu]) == 0
    import json

    stored = json.loads((tmp_path / "sim" / "similarity.json").read_text())["initial_guess"]
    for name, value in _guess_design().items():
        assert math.isclose(stored[name], value, rel_tol=1e-12, abs_tol=1e-15), name
