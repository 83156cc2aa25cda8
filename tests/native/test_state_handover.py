"""An FMU state carried into a new instance flies on as the instance it was taken from (issue 30).

A state of either native FMU (FMI 2 and FMI 3) taken at 15 s of the default entry is set into a
new instance: one of the same process only instantiated, and, serialized, in another process
on another extraction of the FMU (no table loaded there, the resources in another folder), one
only instantiated and one initialised. Each flies on to the ground, and every output at every
communication point equals the uninterrupted flight's bit for bit. Before the fix the state
named its tables by their path and file identity: a fresh instance was refused ("this instance
has loaded no tables"), and so was every other copy of the FMU (fmusim extracts each run anew).
tests/native/state_handover.py runs the FMU in its own processes, so a crash fails the test.
"""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from orchestrator.builds.products import NATIVE3_VEHICLE, ensure

SCRIPT = Path(__file__).with_name("state_handover.py")
SAVE_AT = 150   # state_handover.SAVE_AT: the communication point (of 0.1 s) of the state


def _run(fmu: Path, folder: Path, mode: str) -> dict:
    done = subprocess.run([sys.executable, str(SCRIPT), str(fmu), str(folder), mode], capture_output=True,
                          text=True, timeout=600)
    assert done.returncode == 0, f"the FMU's process died (exit {done.returncode}): {done.stderr[-3000:]}"
    return json.loads(done.stdout)


@pytest.fixture(scope="module", params=["native", "native3"])
def handover(request, native_fmu_path, tmp_path_factory) -> dict:
    fmu = native_fmu_path if request.param == "native" else ensure(NATIVE3_VEHICLE).path
    folder = tmp_path_factory.mktemp(f"handover_{request.param}")
    flown = _run(fmu, folder, "fly")
    restored = _run(fmu, folder, "restore")
    return {"flown": flown, "restored": restored}


def test_the_state_restores_into_every_new_instance(handover):
    statuses = {**handover["flown"]["statuses"], **handover["restored"]["statuses"]}
    assert statuses == {"same_process": 0, "instantiated": 0, "initialised": 0}, (
        handover["flown"]["messages"] + handover["restored"]["messages"])


@pytest.mark.parametrize("flight", ["same_process", "instantiated", "initialised"])
def test_the_restored_flight_is_the_uninterrupted_one_bit_for_bit(handover, flight):
    whole = handover["flown"]["whole"]
    continued = handover["restored"][flight] if flight != "same_process" else handover["flown"][flight]
    assert len(whole) > SAVE_AT + 100                      # to the ground at 41.7 s, past 15 s
    assert whole[SAVE_AT][0] == SAVE_AT * 0.1             # 15 s
    assert continued == whole[SAVE_AT:]                    # every output, every row, the last included
