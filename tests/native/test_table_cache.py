"""The native FMU's process-wide table cache (fmu_src/native/table_cache.c).

Threads: 8 threads x 12 fresh instances at once, under ThreadSanitizer (no data
race) and AddressSanitizer (no leak, no bad access), each flying exactly what
one instance flies alone; the cache holds one entry per table however many
instances share it, and none once the last is freed. Files: a table file
rewritten between two runs of one instance is read again (a new identity).
"""

import json
import os
import subprocess
import zipfile
from pathlib import Path
from xml.etree import ElementTree

import numpy as np
import pytest

from orchestrator.builds.native import CFLAGS
from orchestrator.builds.toolchains import host_compiler
from orchestrator.fmi.master import FmuSession
from orchestrator.io.native_tables import convert_aero_database
from orchestrator.paths import DEFAULT_AERO_DATABASE
from rv6dof.frames import STATE_NAMES

PROGRAM = Path(__file__).with_name("table_cache_threads.c")
SANITIZERS = {"thread": ("-fsanitize=thread", "-g"),
              "address": ("-fsanitize=address,undefined", "-fno-omit-frame-pointer", "-fno-sanitize-recover=all",
                          "-g")}


@pytest.fixture(scope="module")
def unpacked(native_fmu_path, tmp_path_factory):
    folder = tmp_path_factory.mktemp("cache_fmu")
    with zipfile.ZipFile(native_fmu_path) as archive:
        archive.extractall(folder)
        guid = ElementTree.fromstring(archive.read("modelDescription.xml")).get("guid")
    return (folder / "resources").as_uri(), guid


@pytest.mark.parametrize("sanitizer", sorted(SANITIZERS))
def test_instances_on_threads_share_one_table_each_and_leave_none(sanitizer, native_sources, unpacked, tmp_path):
    program = tmp_path / "table_cache_threads"
    flags = [f for f in CFLAGS if f not in ("-fPIC", "-fvisibility=hidden")]
    command = [*host_compiler(), *flags, *SANITIZERS[sanitizer], "-I", str(native_sources),
               *sorted(str(p) for p in native_sources.glob("*.c")), str(PROGRAM), "-o", str(program),
               "-lm", "-lpthread"]
    done = subprocess.run(command, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-4000:]
    env = {"PATH": os.environ.get("PATH", "/usr/bin:/bin"),
           "TSAN_OPTIONS": "halt_on_error=1:exitcode=96",
           "ASAN_OPTIONS": "detect_leaks=1:exitcode=97", "UBSAN_OPTIONS": "halt_on_error=1:exitcode=98"}
    run = subprocess.run([str(program), *unpacked], capture_output=True, text=True, timeout=600, env=env)
    assert run.returncode == 0, run.stdout + run.stderr[-4000:]
    assert "Sanitizer" not in run.stderr and "runtime error" not in run.stderr, run.stderr[-4000:]
    result = json.loads(run.stdout)
    assert result == {"flights": 96, "mismatches": 0, "errors": 0, "entries_after_serial": 0,
                      "most_entries": 2, "entries_after": 0}


def test_a_rewritten_table_file_is_read_again(native_fmu_path, tmp_path):
    """Same instance, same path: new bytes are flown at the next initialisation, and the old
    bytes written back fly the first numbers again."""
    database = tmp_path / "aero.txt"
    convert_aero_database(DEFAULT_AERO_DATABASE, database)
    original = database.read_text()
    lines = original.splitlines()
    # every number of the axial-force grid times 1.5 (the rows after "coefficients.C_A")
    start = next(i for i, line in enumerate(lines) if line.startswith("coefficients.C_A "))
    stop = next(i for i in range(start + 1, len(lines)) if lines[i].startswith("coefficients."))
    changed = lines[:start + 1] + [" ".join(repr(float(x) * 1.5) for x in line.split())
                                   for line in lines[start + 1:stop]] + lines[stop:]
    runs = []
    with FmuSession(native_fmu_path, ("a", "b")) as session:
        for text in (original, "\n".join(changed) + "\n", original):
            database.write_text(text)
            for name in ("a", "b"):
                outcome = session.instances[name].run({"aero_database": str(database)}, STATE_NAMES, 0.01,
                                                      n_steps=300)
                assert outcome.ok, outcome.message
                runs.append(outcome.trajectory.values)
    first, first_b, scaled, scaled_b, again, again_b = runs
    np.testing.assert_array_equal(first, first_b)
    np.testing.assert_array_equal(scaled, scaled_b)
    np.testing.assert_array_equal(first, again)
    speed = STATE_NAMES.index("u")
    assert scaled[-1, speed] < first[-1, speed]       # more drag: slower
