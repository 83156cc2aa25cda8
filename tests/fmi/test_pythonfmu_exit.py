"""A pythonfmu FMU flown by the master leaves nothing for the process's exit to free twice.

The mechanism is in orchestrator/fmi/pythonfmu_exit.py: pythonfmu's export library keeps a
global shared_ptr<PyState> that the exit frees (its static destructor) and then releases again
(the library's destructor, through the stale pointer), a write into freed heap that aborted
the test process ("corrupted double-linked list") when tests/native/test_native_state_messages.py,
tests/fmi/test_stop_status.py, tests/native/test_native3_messages.py and
tests/fmi/test_master_logs.py ran in that order. Whether that write aborts depends on where the
block lies in malloc's bins, so the child reads the shared_ptr itself (its symbol
(anonymous namespace)::pyState, by nm, at the library's load address): empty after the
session's instantiations, where before the fix it held the block.
"""

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
CHILD = '''
import ctypes, json, subprocess, sys
from pathlib import Path
from orchestrator.fmi.master import FmuSession
from rv6dof.frames import STATE_NAMES


def symbols(library):
    listed = subprocess.run(["nm", str(library)], capture_output=True, text=True, check=True).stdout
    return {fields[2]: int(fields[0], 16) for fields in map(str.split, listed.splitlines()) if len(fields) == 3}


with FmuSession(sys.argv[1], ("a", "b")) as session:
    ok = session.instances["a"].run({}, STATE_NAMES, 0.01, n_steps=2).ok
    library = Path(session.unzipped) / "binaries" / "linux64" / f"{session.model_identifier}.so"
    table = symbols(library)
    loaded = ctypes.CDLL(str(library))      # the library the session loaded (the same path)
    base = ctypes.cast(loaded.finalizePythonInterpreter, ctypes.c_void_p).value - table["finalizePythonInterpreter"]
    guard = (ctypes.c_void_p * 2).from_address(base + table["_ZN12_GLOBAL__N_17pyStateE"])
    print(json.dumps({"ok": ok, "guard": [guard[0] or 0, guard[1] or 0]}), flush=True)
'''


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc's exit order and nm")
def test_a_session_on_the_pythonfmu_fmu_leaves_its_interpreter_guard_empty(fmu_path):
    done = subprocess.run([sys.executable, "-c", CHILD, str(fmu_path)], capture_output=True, text=True,
                          timeout=120, cwd=ROOT)
    assert done.returncode == 0, done.stderr[-3000:]
    report = json.loads(done.stdout.splitlines()[-1])
    assert report["ok"]
    assert report["guard"] == [0, 0]         # before the fix: the PyState and its control block
