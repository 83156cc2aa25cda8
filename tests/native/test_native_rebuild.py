"""The native FMU rebuilt from its own sources/ the ways hosts rebuild it, flying the shipped numbers.

Two routes, neither with the project's flags: the plain compiler line
`cc -shared -fPIC sources/*.c -o x.so -lm` (run in the unzipped FMU), and
fmpy's CMake route (`fmpy.build.build_platform_binary`, fmpy 0.3.32), which
compiles the modelDescription's SourceFiles with CMake's Release flags and
links no libm. Each binary must export the fmi2* functions only (an internal
`advance` once bound to glibc's legacy `advance@GLIBC_2.2.5` and crashed the
first doStep) and fly the example target equal to the shipped binary, bit for bit.
"""

import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path
from xml.etree import ElementTree

import numpy as np
import pytest

from orchestrator.builds.products import NATIVE_VEHICLE
from tests.conftest import in_ci

BINARY = f"binaries/linux64/{NATIVE_VEHICLE.name}.so"
TARGET_STEPS, STEP = 1559, 0.01   # the example target: 400,000 ft down to 245,000 ft
N_FMI2_FUNCTIONS = 44             # every fmi2* function of the FMI 2.0 headers


def _unzipped(fmu: Path, folder: Path) -> Path:
    with zipfile.ZipFile(fmu) as archive:
        archive.extractall(folder)
    return folder


def _repacked(unzipped: Path, fmu: Path) -> Path:
    with zipfile.ZipFile(fmu, "w", zipfile.ZIP_DEFLATED) as archive:
        for path in sorted(unzipped.rglob("*")):
            if path.is_file():
                archive.write(path, path.relative_to(unzipped).as_posix())
    return fmu


def exported_symbols(binary: Path) -> list[str]:
    """The names the shared library's dynamic symbol table defines (nm -D --defined-only)."""
    done = subprocess.run(["nm", "-D", "--defined-only", str(binary)], capture_output=True, text=True,
                          check=True)
    return sorted(line.split()[-1] for line in done.stdout.splitlines() if line.strip())


def _flight(run_probe, fmu):
    ops = [{"op": "instantiate", "name": "target"}, {"op": "init", "name": "target", "parameters": {}},
           {"op": "step", "name": "target", "count": TARGET_STEPS, "size": STEP}]
    report = run_probe(ops, fmu=fmu)["report"]
    assert report[1]["status"] == 0 and report[2]["statuses"] == [0] * TARGET_STEPS
    return report[2]["outputs"]


@pytest.fixture(scope="module")
def shipped_flight(run_probe, native_fmu_path):
    return _flight(run_probe, native_fmu_path)


def test_source_files_list_every_packed_c_file(native_fmu_path):
    with zipfile.ZipFile(native_fmu_path) as archive:
        packed = sorted(Path(n).name for n in archive.namelist() if n.startswith("sources/") and n.endswith(".c"))
        root = ElementTree.fromstring(archive.read("modelDescription.xml"))
    listed = [f.get("name") for f in root.find("CoSimulation").find("SourceFiles")]
    assert listed == packed and "fmi2Functions.c" in listed and "interface_table.c" in listed


def test_shipped_binary_exports_only_fmi2_functions(native_fmu_path, tmp_path):
    folder = _unzipped(native_fmu_path, tmp_path / "fmu")
    names = exported_symbols(folder / BINARY)
    assert [n for n in names if not n.startswith("fmi2")] == [] and len(names) == N_FMI2_FUNCTIONS


def test_plain_flags_rebuild_exports_only_fmi2_and_flies_the_same_numbers(run_probe, native_fmu_path,
                                                                           shipped_flight, tmp_path):
    folder = _unzipped(native_fmu_path, tmp_path / "fmu")
    (folder / BINARY).unlink()
    done = subprocess.run(f"cc -shared -fPIC sources/*.c -o {BINARY} -lm", shell=True, cwd=folder,
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    names = exported_symbols(folder / BINARY)
    assert [n for n in names if not n.startswith("fmi2")] == [] and len(names) == N_FMI2_FUNCTIONS
    assert _flight(run_probe, _repacked(folder, tmp_path / f"{NATIVE_VEHICLE.name}.fmu")) == shipped_flight


def _cmake_or_skip() -> None:
    if shutil.which("cmake") is None:
        message = "cmake not found (apt-get install -y cmake): fmpy's build_platform_binary needs it"
        if in_ci():
            pytest.fail(message)
        pytest.skip(message)


@pytest.mark.parametrize("options", [None, {"CMAKE_C_STANDARD_LIBRARIES:STRING": "-lm"}],
                         ids=["as_hosts_call_it", "linking_libm"])
def test_fmpy_build_platform_binary_flies_the_same_numbers(run_probe, native_fmu_path, shipped_flight,
                                                          tmp_path, options):
    """fmpy's CMake route, run in a fresh interpreter as a host would; without -lm the binary takes
    libm's functions from the host process (docs/native_fmu.md), with it it names libm itself."""
    _cmake_or_skip()
    folder = _unzipped(native_fmu_path, tmp_path / "fmu")
    (folder / BINARY).unlink()
    script = ("import sys\nfrom fmpy.build import build_platform_binary\n"
              f"build_platform_binary(sys.argv[1], build_dir=sys.argv[2], cmake_options={options!r})\n")
    (tmp_path / "build").mkdir()
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    done = subprocess.run([sys.executable, "-c", script, str(folder), str(tmp_path / "build")],
                          capture_output=True, text=True, timeout=600, env=env)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    names = exported_symbols(folder / BINARY)
    assert [n for n in names if not n.startswith("fmi2")] == [] and len(names) == N_FMI2_FUNCTIONS
    dynamic = subprocess.run(["readelf", "-d", str(folder / BINARY)], capture_output=True, text=True,
                             check=True).stdout
    assert ("libm.so.6" in dynamic) == (options is not None)
    assert _flight(run_probe, _repacked(folder, tmp_path / f"{NATIVE_VEHICLE.name}.fmu")) == shipped_flight



def _plain_rebuild(fmu: Path, binary: str, tmp_path: Path) -> Path:
    """`fmu` with `binary` rebuilt by `cc -shared -fPIC sources/*.c -lm`, exporting what the shipped one does."""
    folder = _unzipped(fmu, tmp_path / "fmu")
    shipped = exported_symbols(folder / binary)
    (folder / binary).unlink()
    done = subprocess.run(f"cc -shared -fPIC sources/*.c -o {binary} -lm", shell=True, cwd=folder,
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert exported_symbols(folder / binary) == shipped
    return _repacked(folder, tmp_path / fmu.name)


def test_the_fmi3_twin_rebuilds_with_plain_flags_and_flies_the_same_numbers(tmp_path):
    """The FMI 3 twin packs every file it needs (the shared state envelope too)."""
    from fmpy import simulate_fmu

    from orchestrator.builds.products import NATIVE3_VEHICLE, ensure

    fmu = ensure(NATIVE3_VEHICLE).path
    rebuilt = _plain_rebuild(fmu, "binaries/x86_64-linux/RV6DOF_native3.so", tmp_path)
    options = dict(stop_time=3.0, step_size=0.01, output_interval=0.01)
    ours, theirs = simulate_fmu(str(fmu), **options), simulate_fmu(str(rebuilt), **options)
    assert ours.dtype.names == theirs.dtype.names and len(ours) == 301
    for name in ours.dtype.names:
        assert np.array_equal(ours[name], theirs[name]), name


def test_the_native_thrust_law_rebuilds_with_plain_flags_and_flies_the_same_numbers(run_probe, tmp_path):
    """The thrust law packs the FMI 2 layer's files (the state envelope too); its generated
    table is hidden, so the plain build exports the fmi2* functions only."""
    from orchestrator.builds.products import NATIVE_THRUST_LAW, ensure

    fmu = ensure(NATIVE_THRUST_LAW).path
    rebuilt = _plain_rebuild(fmu, "binaries/linux64/ThrustLaw_native.so", tmp_path)
    assert all(name.startswith("fmi2") for name in exported_symbols(
        tmp_path / "fmu" / "binaries" / "linux64" / "ThrustLaw_native.so"))
    ops = [{"op": "instantiate", "name": "law"}, {"op": "init", "name": "law", "parameters": {"thrust_max": 1500.0}},
           {"op": "set", "name": "law", "values": {"a_ref": -20.0, "F_Ax_aero": -700.0, "mass": 12.0}},
           {"op": "step", "name": "law", "count": 3, "size": 0.01}, {"op": "get", "name": "law"}]
    ours, theirs = run_probe(ops, fmu=fmu)["report"], run_probe(ops, fmu=rebuilt)["report"]
    assert ours == theirs and ours[-1]["outputs"][0] > 0.0
