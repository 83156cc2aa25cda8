"""Load build/trajmatch_stepper.so, the compiled stepping loop, when it is current.

The library carries its sources' content hash (orchestrator.builds.loop); one
built from other sources, or none, is not used: the master then flies with its
Python loop (orchestrator/fmi/stepping.py), which gives the same numbers.
TRAJMATCH_LOOP (auto, c or python) says which loop to fly; the CLI checks it
before a command starts (loop_variable_problem).
"""

import ctypes
import os
import threading
from pathlib import Path

from ..builds.loop import holds_hash
from ..builds.products import STEPPER, source_hash
from ..errors import shown

LOOP_VARIABLE = "TRAJMATCH_LOOP"
LOOP_KINDS = ("auto", "c", "python")

_LOADED: dict[str, ctypes.CDLL] = {}
_LOAD_LOCK = threading.Lock()
"""Libraries loaded in this process by path (one missing or stale is looked for again)."""


def wanted_loop() -> str:
    """What $TRAJMATCH_LOOP asks for, lower case (auto when unset or empty)."""
    return os.environ.get(LOOP_VARIABLE, "").strip().lower() or "auto"


def loop_variable_problem() -> str | None:
    """Why $TRAJMATCH_LOOP is not one of LOOP_KINDS, or None."""
    if wanted_loop() in LOOP_KINDS:
        return None
    return f"{LOOP_VARIABLE} = {shown(os.environ[LOOP_VARIABLE])}: must be one of {', '.join(LOOP_KINDS)}"


def load_loop_library(path: Path = STEPPER.path) -> ctypes.CDLL | None:
    """The compiled loop, or None when it is missing or was built from other sources.
    Loaded once per process."""
    key = str(path)
    with _LOAD_LOCK:
        if key not in _LOADED:
            library = _load(Path(path))
            if library is None:
                return None
            _LOADED[key] = library
        return _LOADED[key]


def _load(path: Path) -> ctypes.CDLL | None:
    try:
        wanted = source_hash(STEPPER)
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
