"""A pythonfmu FMU's interpreter guard, released as soon as it is made: nothing left to free twice at exit.

pythonfmu's export library (0.6.4 to 0.7.0 at least, the binary of build/RV6DOF.fmu and
build/ThrustLaw.fmu) keeps a global std::shared_ptr<PyState> from its first fmi2Instantiate
until the library's unload; in a host that already runs Python, as the master does, the PyState
initialises nothing. The library has STB_GNU_UNIQUE symbols (std::regex), so glibc never
unloads it before the process exits, fmpy's freeLibrary (dlclose) included. At exit the
shared_ptr's static destructor (a __cxa_atexit handler) frees the PyState's block, and then
the library's destructor (onLibraryUnload, run by _dl_fini) calls finalizePythonInterpreter,
which releases the stale pointer again: it decrements a count in the freed block. Where that
block sits in a malloc bin, the next free in the exit (libgfortran's, from numpy) aborts the
host: "corrupted double-linked list", returncode -6 (tests/fmi/test_pythonfmu_exit.py).

finalizePythonInterpreter (pyState = nullptr, the only thing it has ever done) called right
after each fmi2Instantiate releases the guard while the pointer is good; the exit then finds
an empty shared_ptr twice. The next fmi2Instantiate of that library makes a new one, released
the same way.
"""

import ctypes

RELEASE = "finalizePythonInterpreter"
"""The export library's C function that empties its shared_ptr<PyState> (pythonfmu >= 0.6.4)."""


def release_interpreter_guard(library: ctypes.CDLL) -> bool:
    """Call `library`'s finalizePythonInterpreter if it has one (a pythonfmu FMU's binary, after an
    fmi2Instantiate, in a host that runs Python): whether it had one."""
    try:
        release = getattr(library, RELEASE)
    except AttributeError:       # not a pythonfmu FMU
        return False
    release.argtypes = []
    release.restype = None
    release()
    return True
