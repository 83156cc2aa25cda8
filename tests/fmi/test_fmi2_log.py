"""FMI 2 log messages reach their caller, and no other fmpy caller's logger can crash the host.

fmpy's C proxy for the variadic FMI 2 logger (fmpy/logging) holds one Python logger for the
whole process, the one registered last. fmpy.simulate_fmu(logger=...) registers its own and
frees it when it returns; before orchestrator/fmi/fmi2_log.py the master's sessions, and the
test helpers of tests/native (one logger per instance), used that proxy: an FMU of a session
then called freed memory when it logged, and the process died of a segmentation fault. Each
sequence runs in a child interpreter, so a crash fails the test rather than the test run.
"""

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SEQUENCE = '''
import gc, sys
from ctypes import byref
import fmpy
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
from fmpy.logging import addLoggerProxy
from orchestrator.fmi.master import FmuSession
from rv6dof.frames import STATE_NAMES

fmu = sys.argv[1]
with FmuSession(fmu, ("candidate",)) as session:
    fmpy.simulate_fmu(fmu, stop_time=0.02, output_interval=0.01, logger=lambda *_: None)
    gc.collect()                   # simulate_fmu's logger is freed; fmpy's proxy still names it
    refused = session.instances["candidate"].run({"m": -1.0}, STATE_NAMES, 0.01, n_steps=2)
    print("session:", refused.message, flush=True)

heard = []                         # a user's own logger on fmpy's proxy, then a session
callbacks = fmi2CallbackFunctions()
callbacks.logger = fmi2CallbackLoggerTYPE(lambda _e, _n, _s, _c, text: heard.append(text.decode()))
addLoggerProxy(byref(callbacks))
md = read_model_description(fmu)
user = FMU2Slave(guid=md.guid, unzipDirectory=extract(fmu), modelIdentifier=md.coSimulation.modelIdentifier,
                 instanceName="user")
user.instantiate(callbacks=callbacks)
with FmuSession(fmu, ("candidate",)):
    user.dll.fmi2DoStep(user.component, 0.0, 0.01, 1)   # refused before initialisation: logged
print("user:", "; ".join(heard), flush=True)
user.freeInstance()
'''


def test_the_master_logs_through_a_proxy_apart_from_fmpys():
    from orchestrator.fmi.fmi2_log import fmpy_proxy, private_proxy

    assert private_proxy() not in (None, fmpy_proxy())
    assert private_proxy() == private_proxy()      # loaded once


@pytest.fixture(scope="module")
def sequence(native_fmu_path) -> subprocess.CompletedProcess:
    """SEQUENCE on the native FMU, in a child interpreter."""
    return subprocess.run([sys.executable, "-c", SEQUENCE, str(native_fmu_path)], capture_output=True, text=True,
                          timeout=120, cwd=ROOT)


def test_a_session_hears_its_fmu_after_fmpy_frees_a_logger_of_its_own(sequence):
    """Before the fix: the session's refusal message called the freed logger (returncode -11)."""
    assert sequence.returncode == 0, sequence.stderr[-3000:]
    assert "session: candidate: parameter m = -1.0 must be >=" in sequence.stdout, sequence.stdout


def test_a_session_leaves_a_users_fmpy_logger_alone(sequence):
    """A user's logger on fmpy's proxy keeps its FMU's messages while a session is made (before,
    the session took fmpy's proxy over and the message was dropped)."""
    assert sequence.returncode == 0, sequence.stderr[-3000:]
    assert "user: fmi2DoStep: not allowed in instantiated" in sequence.stdout, sequence.stdout


def test_the_state_message_tests_then_fmpy_defaults_in_one_process(native_fmu_path):
    """The order that crashed: FMI 2 instances logging through test helpers, freed, then fmpy's
    default callbacks, whose FMU logs the ground at the discarded step."""
    nodes = ["tests/native/test_native_state_messages.py::test_a_state_of_another_build_names_its_version",
             "tests/native/test_native3_messages.py::test_the_fmi2_fmu_still_names_fmi2_do_step",
             "tests/fmi/test_stop_status.py::test_fmi2_status_after_a_discarded_step"]
    done = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", *nodes],
                          capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    assert "5 passed" in done.stdout, done.stdout[-3000:]
