"""ecos and libcosim fly the vehicle to the ground and past it (issue 30): each FMU stops there, the
host does not crash, and what it reads then is the last good state.

The default entry reaches the ground in the step from 41.71 s (steps of 0.01 s). Each host runs the
pythonfmu FMU and the native one in a fresh interpreter (tests/fmi/to_ground.py) to 50 s:
- fmpy (the reference) gets fmi2Discard at step 4171 and fmi2Terminated true;
- libcosim stops its execution at that step ("Step not complete"), at 41.71 s, its states those of
  fmpy making libcosim's calls (integer nanoseconds) bit for bit;
- ecos 0.7.2 ignores the discard and steps on to 50 s, each later step refused by the FMU, its
  states those of fmpy at the ground bit for bit (its accumulated times move no state: the
  dynamics do not depend on t).
"""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.hosts
SCRIPT = Path(__file__).with_name("to_ground.py")
GROUND_STEP = 4171
"""The step (of 0.01 s, from 41.71 s) in which the default entry reaches the ground."""


def _fly(host: str, fmu: Path, workdir: Path) -> dict:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "LD_PRELOAD")}
    env["TMPDIR"] = str(workdir)
    done = subprocess.run([sys.executable, str(SCRIPT), host, str(fmu)], capture_output=True, text=True,
                          timeout=900, env=env, cwd=str(workdir))
    assert done.returncode == 0, f"{host} on {fmu.name}: exit {done.returncode}\n{done.stderr[-3000:]}"
    return json.loads(done.stdout.splitlines()[-1])


@pytest.fixture(scope="module", params=["RV6DOF", "RV6DOF_native"])
def vehicle(request, fmu, tmp_path_factory) -> Path:
    """A private copy of the pythonfmu FMU (tests/fmi/conftest.py's) or of the native one."""
    if request.param == "RV6DOF":
        return fmu
    from orchestrator.builds.products import NATIVE_VEHICLE, ensure

    copy = tmp_path_factory.mktemp("native_to_ground") / "RV6DOF_native.fmu"
    shutil.copyfile(ensure(NATIVE_VEHICLE).path, copy)
    return copy


def test_fmpy_stops_at_the_ground_step(vehicle, tmp_path):
    flown = _fly("fmpy", vehicle, tmp_path)
    assert (flown["failed_at"], flown["end_s"]) == (GROUND_STEP, GROUND_STEP * 0.01)
    assert flown["error"] == "fmi2DoStep failed with status 2 (discard). (fmi2Terminated True)"
    assert -flown["states"][2] > 0.0                            # above the ground: the last good state


def test_libcosim_ends_its_run_at_the_ground_on_the_last_good_state(libcosim, vehicle, tmp_path):
    flown = _fly("libcosim", vehicle, tmp_path)
    assert (flown["failed_at"], flown["end_s"]) == (GROUND_STEP, 41.71)
    assert "Step not complete" in flown["error"]
    assert flown["states"] == _fly("fmpy-ns", vehicle, tmp_path)["states"]


def test_ecos_steps_past_the_ground_on_the_last_good_state(ecos_api, vehicle, tmp_path):
    flown = _fly("ecos-api", vehicle, tmp_path)
    assert flown["failed_at"] is None
    assert flown["end_s"] == pytest.approx(50.0, abs=1e-9)
    assert flown["states"] == _fly("fmpy", vehicle, tmp_path)["states"]
