"""Fly a native FMU's binary for another platform from this Linux machine: a C master
(tests/native/fly_master.c) compiled for that platform, run under wine (Windows) or
qemu-user (Linux aarch64), or natively (Linux x86-64).

Nothing is mocked: the FMU's own binary is loaded by a Windows or aarch64
program (LoadLibrary / dlopen) and flies the example target trajectory.
"""

import os
import shutil
import subprocess
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from fmpy import read_model_description

from orchestrator.builds.toolchains import TARGET_BY_NAME, fmi_header_dir

MASTER = Path(__file__).with_name("fly_master.c")
QEMU_SYSROOT = "/usr/aarch64-linux-gnu"


class PlatformUnavailable(RuntimeError):
    """A compiler or emulator this platform needs is not installed (the message says which)."""


@dataclass(frozen=True)
class Platform:
    """A binaries/ folder and how to run a master for it here."""

    folder: str                # binaries/<folder>
    target: str                # orchestrator.builds.toolchains name
    runner: str                # native, wine or qemu

    @property
    def windows(self) -> bool:
        return self.runner == "wine"


FMI2_PLATFORMS = {"linux64": Platform("linux64", "x86_64-linux", "native"),
                  "win64": Platform("win64", "x86_64-windows", "wine")}
FMI3_PLATFORMS = {"x86_64-linux": Platform("x86_64-linux", "x86_64-linux", "native"),
                  "x86_64-windows": Platform("x86_64-windows", "x86_64-windows", "wine"),
                  "aarch64-linux": Platform("aarch64-linux", "aarch64-linux", "qemu")}


def runner_command(platform: Platform) -> list[str]:
    """The emulator's argv prefix ([] natively); PlatformUnavailable when it is not installed."""
    if platform.runner == "native":
        return []
    program = {"wine": "wine", "qemu": "qemu-aarch64-static"}[platform.runner]
    package = {"wine": "wine wine64", "qemu": "qemu-user-static"}[platform.runner]
    path = shutil.which(program)
    if path is None:
        raise PlatformUnavailable(f"{program} not found (apt-get install {package})")
    if platform.runner == "qemu":
        if not Path(QEMU_SYSROOT, "lib", "ld-linux-aarch64.so.1").is_file():
            raise PlatformUnavailable(f"{QEMU_SYSROOT} has no aarch64 C library "
                                      "(apt-get install gcc-aarch64-linux-gnu)")
        return [path, "-L", QEMU_SYSROOT]
    return [path]


def compile_master(platform: Platform, folder: Path) -> Path:
    """fly_master.c compiled for the platform into `folder`."""
    target = TARGET_BY_NAME[platform.target]
    command = target.command()
    if command is None:
        raise PlatformUnavailable(f"no compiler for {platform.target} ({target.install})")
    output = folder / ("fly_master.exe" if platform.windows else f"fly_master_{platform.target}")
    link = [] if platform.windows else ["-ldl"]
    argv = [*command, "-std=c11", "-O2", "-Wall", "-Wextra", "-Werror", "-I", str(fmi_header_dir()),
            str(MASTER), "-o", str(output), *link]
    done = subprocess.run(argv, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    return output


@dataclass
class UnpackedFmu:
    folder: Path
    token: str
    identifier: str
    fmi_version: str
    variables: dict        # name -> fmpy ModelVariable

    @classmethod
    def of(cls, fmu: Path, folder: Path) -> "UnpackedFmu":
        with zipfile.ZipFile(fmu) as archive:
            archive.extractall(folder)
        description = read_model_description(str(fmu))
        return cls(folder, description.guid, description.coSimulation.modelIdentifier,
                   description.fmiVersion, {v.name: v for v in description.modelVariables})

    def binary(self, platform: Platform) -> Path:
        suffix = TARGET_BY_NAME[platform.target].suffix
        return self.folder / "binaries" / platform.folder / f"{self.identifier}{suffix}"


def _windows_path(path: Path) -> str:
    return "Z:" + str(path).replace("/", "\\")   # wine maps / to drive Z:


def _parameter_arguments(fmu: UnpackedFmu, parameters: dict) -> list[str]:
    arguments = []
    for name, value in parameters.items():
        variable = fmu.variables[name]
        if variable.type in ("Real", "Float64"):
            arguments.append(f"r:{variable.valueReference}={float(value).hex()}")   # hex: exact in any strtod
        elif variable.type == "Boolean":
            arguments.append(f"b:{variable.valueReference}={int(bool(value))}")
        else:
            arguments.append(f"s:{variable.valueReference}={value}")
    return arguments


def fly(platform: Platform, master: Path, fmu: UnpackedFmu, parameters: dict, outputs: tuple[str, ...],
        steps: int, step: float, env: dict | None = None) -> np.ndarray:
    """Rows (t, outputs...) of the master flying the FMU's binary for `platform`."""
    binary, resources = fmu.binary(platform), fmu.folder / "resources"
    assert binary.is_file(), f"the FMU has no {binary.relative_to(fmu.folder)}"
    fmi3 = fmu.fmi_version.startswith("3")
    if platform.windows:
        library = _windows_path(binary)
        location = _windows_path(resources) + "\\" if fmi3 else "file:///" + _windows_path(resources).replace("\\", "/")
    else:
        library = str(binary)
        location = f"{resources}/" if fmi3 else resources.as_uri()
    vrs = ",".join(str(fmu.variables[name].valueReference) for name in outputs)
    argv = [*runner_command(platform), str(master), "3" if fmi3 else "2", library, location, fmu.token,
            str(steps), repr(step), vrs, *_parameter_arguments(fmu, parameters)]
    done = subprocess.run(argv, capture_output=True, text=True, timeout=600, env={**os.environ, **(env or {})})
    assert done.returncode == 0, f"{' '.join(argv[:3])}... exit {done.returncode}: {done.stderr[-3000:]}"
    return np.array([[float(x) for x in line.split(",")] for line in done.stdout.splitlines()])


def deviations(flown: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """max |flown - reference| per column, relative to the reference column's range (max - min)."""
    span = np.ptp(reference, axis=0)
    return np.max(np.abs(flown - reference), axis=0) / np.where(span > 0, span, 1.0)
