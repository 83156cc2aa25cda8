"""Build build/trajmatch_stepper.so, the master's compiled stepping loop.

orchestrator/builds/native_loop/stepper.c is compiled with the host's C compiler
(orchestrator.builds.toolchains.host_compiler) against fmpy's FMI 2.0 headers;
its content hash (orchestrator.builds.products.source_hash) is compiled into the
library (tm_source_hash), so a library left from older sources is never used
(orchestrator.fmi.loop): the master then flies with its Python loop
(orchestrator/fmi/stepping.py), which gives the same numbers.
"""

import os
import subprocess
import tempfile
from pathlib import Path

from ..errors import shown
from ..paths import BUILD, BUILD_DIR_VARIABLE
from .package import BuildError
from .toolchains import fmi_header_dir, host_compiler

LOOP_SOURCE = Path(__file__).resolve().parent / "native_loop" / "stepper.c"
LOOP_CFLAGS = ("-std=c11", "-O2", "-Wall", "-Wextra", "-Werror", "-fPIC", "-fvisibility=hidden")


def loop_headers() -> list[Path]:
    """The FMI header stepper.c includes (fmpy's)."""
    return [fmi_header_dir() / "fmi2FunctionTypes.h"]


def holds_hash(path: Path, wanted: str) -> bool:
    """Whether the library file carries `wanted` as its compiled-in source hash (read as
    bytes: loading it would pin this version in the process)."""
    try:
        return wanted.encode() in Path(path).read_bytes()
    except OSError:
        return False


def build_loop_library(dest: Path, wanted: str) -> None:
    """Compile the loop into `dest` with `wanted` as its source hash (atomically)."""
    dest.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="trajmatch_loop_", dir=dest.parent) as work:
        partial = Path(work) / dest.name
        command = [*host_compiler(), *LOOP_CFLAGS, f'-DTM_SOURCE_HASH="{wanted}"', "-shared",
                   "-I", str(loop_headers()[0].parent), str(LOOP_SOURCE), "-o", str(partial)]
        done = subprocess.run(command, capture_output=True, text=True, timeout=300)
        if done.returncode != 0:
            raise BuildError(f"{' '.join(command)}:\n{done.stderr[-4000:]}")
        os.replace(partial, dest)


def build_folder_problem() -> str | None:
    """Why $TRAJMATCH_BUILD_DIR cannot hold the builds (a file, or a path through one), or None:
    checked before a command starts."""
    there = next(p for p in (BUILD, *BUILD.parents) if p.exists())
    if os.environ.get(BUILD_DIR_VARIABLE) and not there.is_dir():
        return (f"{BUILD_DIR_VARIABLE} = {shown(os.environ[BUILD_DIR_VARIABLE])}: is not a folder"
                + ("" if there == BUILD else f" ({there} is not one)"))
    return None
