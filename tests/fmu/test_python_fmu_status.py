"""The statuses docs/interop.md ("Error statuses of the pythonfmu FMU") gives for two refused
calls (issue "reliability round 4", item 33c): fmi2GetReal of an unknown value reference and
fmi2SetReal of a fixed parameter after initialisation are fmi2Error in the native FMU and
fmi2OK with a logged error in the pythonfmu FMU, because pythonfmu 0.7.0 turns every Python
exception of a slave into fmi2Fatal. Each fact the section states is pinned here, so the page
stays true: when one fails, pythonfmu changed and the section (and RV6DOF.py) needs another look.
"""

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

from rv6dof.interface import VALUE_REFERENCES

ROOT = Path(__file__).resolve().parents[2]
CALLS = Path(__file__).with_name("status_calls.py")
DOC = ROOT / "docs" / "interop.md"
FMI_OK, FMI_ERROR, FMI_FATAL = 0, 3, 4
UNKNOWN, M = 9999, VALUE_REFERENCES["m"]
GET_UNKNOWN, SET_FIXED = {"get": [UNKNOWN]}, {"set": [M], "values": [99.0]}
PROGRAM = [GET_UNKNOWN, {"get": [M, UNKNOWN]}, SET_FIXED, {"get": [M]}, {"step": 0.01}]
WORDS = [f"a: value reference {UNKNOWN} is not a Real variable"] * 2 + [
    f"a: value reference {M}: m is a fixed parameter, set only before initialization ends"]
M_DEFAULT = 149.96


def _calls(fmu: Path, calls: list, logging: bool = True) -> dict:
    """tests/fmu/status_calls.py on `fmu` in a fresh interpreter."""
    program = json.dumps({"fmu": str(fmu), "logging": logging, "calls": calls})
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    done = subprocess.run([sys.executable, str(CALLS)], input=program, capture_output=True, text=True,
                          timeout=300, env=env, cwd=str(ROOT / "tests"))
    assert done.returncode == 0, done.stderr[-3000:]
    return json.loads(done.stdout)


def _section() -> str:
    """docs/interop.md's section, to the next heading or the end."""
    text = DOC.read_text()
    start = text.index("### Error statuses of the pythonfmu FMU")
    end = text.find("\n#", start + 1)
    return text[start:end if end >= 0 else len(text)]


def test_the_native_fmu_returns_fmi2_error_and_writes_nothing(native_fmu_path):
    report = _calls(native_fmu_path, PROGRAM)
    statuses = [r["status"] for r in report["results"]]
    assert statuses == [FMI_ERROR, FMI_ERROR, FMI_ERROR, FMI_OK, FMI_OK]
    assert report["results"][0]["values"] == [-1.0] and report["results"][1]["values"] == [-1.0, -1.0]
    assert report["results"][3]["values"] == [M_DEFAULT]                      # m kept
    assert report["messages"] == [[FMI_ERROR, "logStatusError", words] for words in WORDS]
    quiet = _calls(native_fmu_path, PROGRAM, logging=False)                  # errors whatever loggingOn says
    assert quiet["messages"] == report["messages"] and quiet["results"] == report["results"]


def test_the_python_fmu_returns_fmi2_ok_and_logs_the_same_words(fmu_path):
    report = _calls(fmu_path, PROGRAM)
    statuses = [r["status"] for r in report["results"]]
    assert statuses == [FMI_OK] * 5
    assert math.isnan(report["results"][0]["values"][0])                       # NaN for the unknown one
    (known, unknown) = report["results"][1]["values"]
    assert known == M_DEFAULT and math.isnan(unknown)
    assert report["results"][3]["values"] == [M_DEFAULT]                      # m kept
    assert report["messages"] == [[FMI_ERROR, "logStatusError", words] for words in WORDS]
    quiet = _calls(fmu_path, PROGRAM, logging=False)                         # pythonfmu drops every message
    assert quiet["messages"] == [] and [r["status"] for r in quiet["results"]] == statuses


RAISING_SLAVE = '''
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class RaisingStatusProbe(Fmi2Slave):
    """get_real and set_real refuse by raising, as a slave would to return fmi2Error."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.m = 1.0
        self.register_variable(Real("m", causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed))

    def get_real(self, vrs):
        if any(vr != 0 for vr in vrs):
            raise LookupError("value reference is not a Real variable")
        return super().get_real(vrs)

    def set_real(self, vrs, values):
        raise ValueError("m is a fixed parameter")

    def do_step(self, current_time, step_size):
        return True
'''


@pytest.fixture(scope="module")
def raising_fmu(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("raising")
    script = folder / "RaisingStatusProbe.py"
    script.write_text(RAISING_SLAVE)
    done = subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", str(script), "-d", str(folder)],
                          capture_output=True, text=True, timeout=300, cwd=str(folder))
    assert done.returncode == 0, done.stderr
    return folder / "RaisingStatusProbe.fmu"


@pytest.mark.parametrize("call, where", [(GET_UNKNOWN, "[getReal]"), (SET_FIXED, "[setReal]")])
def test_an_exception_of_a_pythonfmu_slave_is_fatal_never_error(raising_fmu, call, where):
    """The section's reason: whatever a slave raises, the wrapper returns fmi2Fatal
    (PySlaveInstance::handle_py_exception throws pythonfmu::fatal_error)."""
    report = _calls(raising_fmu, [call])
    assert [r["status"] for r in report["results"]] == [FMI_FATAL]
    (status, _, text) = report["messages"][-1]
    assert status == FMI_FATAL and text.startswith(f"Fatal py exception encountered: {where} PyObject_CallMethod")


def test_the_doc_names_these_calls_and_words():
    section = _section()
    for fact in ("`fmi2GetReal(c, [9999], 1, value)`", "`fmi2SetReal(c, [vr of m], 1, [99.0])`",
                 "value reference 9999 is not a Real variable",
                 "m is a fixed parameter, set only before initialization ends",
                 "PySlaveInstance::handle_py_exception", "pythonfmu::fatal_error",
                 "tests/fmu/test_python_fmu_status.py"):
        assert fact in section, fact
