"""The native FMU under AddressSanitizer and UndefinedBehaviorSanitizer, driven by a C master.

The FMU's packed sources are compiled with -fsanitize=address,undefined into a
shared library that tests/native/master.c loads with dlopen in a clean
environment (no LD_PRELOAD, no PYTHONPATH): any leak, out-of-bounds access or
undefined behaviour fails the run.
"""

import json
import os
import subprocess
import zipfile
from pathlib import Path
from xml.etree import ElementTree

import pytest

from orchestrator.builds.native import CFLAGS, compile_library
from orchestrator.builds.toolchains import host_compiler

MASTER = Path(__file__).with_name("master.c")
SANITIZE = ("-fsanitize=address,undefined", "-fno-omit-frame-pointer", "-fno-sanitize-recover=all", "-g")


@pytest.fixture(scope="module")
def sanitized(native_fmu_path, native_sources, tmp_path_factory):
    """(master executable, library, resources URI, GUID), all built with the sanitizers."""
    work = tmp_path_factory.mktemp("sanitized")
    library = work / "RV6DOF_native.so"
    compile_library(native_sources, library, extra=SANITIZE)
    master = work / "master"
    command = [*host_compiler(), *[f for f in CFLAGS if f not in ("-fPIC", "-fvisibility=hidden")], *SANITIZE,
               "-I", str(native_sources), str(MASTER), "-o", str(master), "-ldl", "-lm"]
    done = subprocess.run(command, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    with zipfile.ZipFile(native_fmu_path) as archive:
        archive.extractall(work / "fmu")
        guid = ElementTree.fromstring(archive.read("modelDescription.xml")).get("guid")
    return master, library, (work / "fmu" / "resources").as_uri(), guid


def test_c_master_flies_the_fmu_clean_under_asan_and_ubsan(sanitized):
    master, library, resources, guid = sanitized
    env = {"PATH": os.environ.get("PATH", "/usr/bin:/bin"),
           "ASAN_OPTIONS": "detect_leaks=1:abort_on_error=0:exitcode=97",
           "UBSAN_OPTIONS": "halt_on_error=1:print_stacktrace=1:exitcode=98"}
    done = subprocess.run([str(master), str(library), resources, guid], capture_output=True, text=True,
                          timeout=600, env=env)
    assert done.returncode == 0, done.stdout + done.stderr[-4000:]
    assert "Sanitizer" not in done.stderr and "runtime error" not in done.stderr, done.stderr[-4000:]
    result = json.loads(done.stdout)
    assert result["version"] == "2.0"
    assert result["ok_steps"] == 1500
    assert result["altitude_first"] == 121920.0 and 0.0 < result["altitude_final"] < 121920.0
    assert result["replay_equal"] == 1 and result["serialized_equal"] == 1
    assert result["corrupt_refused"] == result["corrupt_tried"] > 150          # fmi2Error, each
    assert (result["nan_step"], result["cap_step"]) == (2, 2)                  # fmi2Discard
    assert (result["bad_exit"], result["bad_step"]) == (0, 2)          # fmi2OK, fmi2Discard
    assert result["bad_errors"] == 2                                    # the parameter, the refusal
    assert 0 <= result["exit_step"] < 100
    assert (result["wgs84_steps"], result["wgs84_moved"], result["wgs84_replay_equal"],
            result["bad_earth_named"]) == (1500, 1, 1, 1)
    # a motor burning out at 8.09 s: 10 s flown, the state taken at 5 s replays through the
    # burn-out (logged again) to the same outputs; then the dry vehicle, no thrust
    assert (result["burn_ok"], result["burnouts_first"], result["burnouts_replayed"],
            result["burn_replay_equal"]) == (1000, 1, 1, 1)
    assert 0.0 < result["mid_left"] < 1.5 and result["left"] == 0.0
    assert (result["dry_mass"], result["applied"]) == (149.96, 0.0)
    assert result["pulling_named"] == 1
    assert result["unsupported"] == 3                                   # fmi2Error
