"""The compiled stepping loop under AddressSanitizer and UndefinedBehaviorSanitizer.

The loop's source is compiled with -fsanitize=address,undefined (and the hash the
master checks), and the loop's own tests (tests/fmi/test_stepping.py: both FMUs,
the three-FMU system, growing rows, failing steps and starts, threads) run in a
child interpreter with the sanitizers' runtimes preloaded and that library in
place of build/trajmatch_stepper.so. Any out-of-bounds access or undefined
behaviour in the loop fails the run (leak checking is off: the interpreter keeps
memory to its exit by design).
"""

import os
import subprocess
import sys
from pathlib import Path

from orchestrator.builds.loop import LOOP_CFLAGS, LOOP_SOURCE
from orchestrator.builds.products import STEPPER, source_hash
from orchestrator.builds.toolchains import fmi_header_dir, host_compiler

SANITIZE = ("-fsanitize=address,undefined", "-fno-omit-frame-pointer", "-fno-sanitize-recover=all", "-g")
ROOT = Path(__file__).resolve().parents[2]
RUNNER = '''
import sys
import pytest
from orchestrator.fmi import loop, stepping
library = loop.load_loop_library(sys.argv[1])
assert library is not None, "the sanitized loop library was refused"
calls = [0]
run = library.tm_run
def counted(plan):
    calls[0] += 1
    return run(plan)
library.tm_run = counted
stepping.load_loop_library = lambda path=None: library
code = pytest.main(["-q", "-p", "no:cacheprovider", "tests/fmi/test_stepping.py", "-k", "not rebuilt"])
print(f"sanitized loop calls: {calls[0]}")
sys.exit(code)
'''


def _runtime(name: str) -> str:
    return subprocess.run([*host_compiler(), f"-print-file-name={name}"], capture_output=True, text=True,
                          check=True).stdout.strip()


def test_the_stepping_tests_pass_with_the_loop_under_asan_and_ubsan(tmp_path):
    library = tmp_path / "trajmatch_stepper.so"
    command = [*host_compiler(), *LOOP_CFLAGS, *SANITIZE, f'-DTM_SOURCE_HASH="{source_hash(STEPPER)}"', "-shared",
               "-I", str(fmi_header_dir()), str(LOOP_SOURCE), "-o", str(library)]
    built = subprocess.run(command, capture_output=True, text=True, timeout=300)
    assert built.returncode == 0, built.stderr
    env = {**os.environ, "LD_PRELOAD": f"{_runtime('libasan.so')}:{_runtime('libubsan.so')}",
           "ASAN_OPTIONS": "detect_leaks=0:verify_asan_link_order=0:exitcode=97",
           "UBSAN_OPTIONS": "halt_on_error=1:print_stacktrace=1:exitcode=98"}
    done = subprocess.run([sys.executable, "-c", RUNNER, str(library)], cwd=ROOT, capture_output=True,
                          text=True, timeout=600, env=env)
    output = done.stdout + done.stderr
    assert done.returncode == 0, output[-6000:]
    assert "runtime error" not in output and "AddressSanitizer" not in output, output[-6000:]
    calls = int(output.split("sanitized loop calls: ")[1].split()[0])
    assert calls >= 20, output[-2000:]      # the flights went through the sanitized library (40 when written)
