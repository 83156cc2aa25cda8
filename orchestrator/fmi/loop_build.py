"""Build and load build/trajmatch_stepper.so, the master's compiled stepping loop.

orchestrator/fmi/native_loop/stepper.c is compiled with the system C compiler
(CC, default gcc) against fmpy's FMI 2.0 headers; the sha256 of its source,
flags and compiler is compiled into the library (tm_source_hash), so a library
left from older sources is never used: the master then flies with its Python
loop (orchestrator/fmi/stepping.py), which gives the same numbers.
`trajmatch build` builds it beside the FMUs. TRAJMATCH_LOOP (read by stepping.loop_kind)
and TRAJMATCH_BUILD_DIR are checked here before a command starts (environment_problems).
"""

import ctypes
import hashlib
import os
import subprocess
import tempfile
import threading
from dataclasses import dataclass
from pathlib import Path

from ..errors import shown
from ..paths import BUILD, BUILD_DIR_VARIABLE
from .build import BuildError

LOOP_SOURCE = Path(__file__).resolve().parent / "native_loop" / "stepper.c"
LOOP_LIBRARY = BUILD / "trajmatch_stepper.so"
LOOP_VARIABLE = "TRAJMATCH_LOOP"
LOOP_KINDS = ("auto", "c", "python")
LOOP_CFLAGS = ("-std=c11", "-O2", "-Wall", "-Wextra", "-Werror", "-fPIC", "-fvisibility=hidden")


class LoopBuildError(BuildError):
    """The stepping loop could not be compiled."""


@dataclass(frozen=True)
class LoopBuildResult:
    path: Path
    source_hash: str
    rebuilt: bool


_LOADED: dict[str, object] = {}
_LOAD_LOCK = threading.Lock()
"""Libraries loaded in this process by path (None: missing or stale when looked for)."""


def wanted_loop() -> str:
    """What $TRAJMATCH_LOOP asks for, lower case (auto when unset or empty)."""
    return os.environ.get(LOOP_VARIABLE, "").strip().lower() or "auto"


def loop_variable_problem() -> str | None:
    """Why $TRAJMATCH_LOOP is not one of LOOP_KINDS, or None."""
    if wanted_loop() in LOOP_KINDS:
        return None
    return f"{LOOP_VARIABLE} = {shown(os.environ[LOOP_VARIABLE])}: must be one of {', '.join(LOOP_KINDS)}"


def environment_problems() -> list[str]:
    """What is wrong with $TRAJMATCH_LOOP and with $TRAJMATCH_BUILD_DIR (a file, or a path
    through one, cannot hold the builds): checked before a command starts."""
    problems = [loop_variable_problem()]
    there = next(p for p in (BUILD, *BUILD.parents) if p.exists())
    if os.environ.get(BUILD_DIR_VARIABLE) and not there.is_dir():
        problems.append(f"{BUILD_DIR_VARIABLE} = {shown(os.environ[BUILD_DIR_VARIABLE])}: is not a folder"
                        + ("" if there == BUILD else f" ({there} is not one)"))
    return [p for p in problems if p]


def _compiler() -> str:
    from .native_build import compiler

    return compiler()


def source_hash() -> str:
    """sha256 over the loop's source, the FMI header it includes and the flags."""
    from .native_build import fmi_header_dir

    digest = hashlib.sha256(f"{' '.join(LOOP_CFLAGS)}\n".encode())
    digest.update(LOOP_SOURCE.read_bytes())
    digest.update((fmi_header_dir() / "fmi2FunctionTypes.h").read_bytes())
    return digest.hexdigest()


def holds_hash(path: Path, wanted: str) -> bool:
    """Whether the library file carries `wanted` as its compiled-in source hash (read as
    bytes: loading it would pin this version in the process)."""
    try:
        return wanted.encode() in Path(path).read_bytes()
    except OSError:
        return False


def ensure_loop_library(dest: Path = LOOP_LIBRARY, force: bool = False) -> LoopBuildResult:
    """Compile `dest` unless it already holds the current sources' loop."""
    from .native_build import fmi_header_dir

    dest = Path(dest)
    wanted = source_hash()
    if not force and holds_hash(dest, wanted):
        return LoopBuildResult(dest, wanted, rebuilt=False)
    cc = _compiler()
    dest.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="trajmatch_loop_", dir=dest.parent) as work:
        partial = Path(work) / dest.name
        command = [cc, *LOOP_CFLAGS, f'-DTM_SOURCE_HASH="{wanted}"', "-shared", "-I", str(fmi_header_dir()),
                   str(LOOP_SOURCE), "-o", str(partial)]
        done = subprocess.run(command, capture_output=True, text=True, timeout=300)
        if done.returncode != 0:
            raise LoopBuildError(f"{' '.join(command)}:\n{done.stderr[-4000:]}")
        os.replace(partial, dest)
    with _LOAD_LOCK:
        if _LOADED.get(str(dest)) is None:
            _LOADED.pop(str(dest), None)     # found missing or stale before: look again
    return LoopBuildResult(dest, wanted, rebuilt=True)


def load_loop_library(path: Path = LOOP_LIBRARY) -> ctypes.CDLL | None:
    """The compiled loop, or None when it is missing or was built from other sources.
    Loaded once per process."""
    key = str(path)
    with _LOAD_LOCK:
        if key not in _LOADED:
            _LOADED[key] = _load(Path(path))
        library = _LOADED[key]
    return library if isinstance(library, ctypes.CDLL) else None


def _load(path: Path) -> ctypes.CDLL | None:
    try:
        wanted = source_hash()
    except OSError:
        return None
    if not holds_hash(path, wanted):
        return None
    library = ctypes.CDLL(str(path))
    library.tm_source_hash.restype = ctypes.c_char_p
    if library.tm_source_hash().decode() != wanted:
        return None
    library.tm_run.restype = ctypes.c_int
    library.tm_run.argtypes = [ctypes.c_void_p]
    library.tm_plan_size.restype = ctypes.c_size_t
    return library
