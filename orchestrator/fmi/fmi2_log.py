"""FMI 2 callbacks whose FMU log messages reach the caller that made them, on a proxy of our own.

An FMI 2 FMU logs through a variadic fmi2CallbackLogger, which a ctypes callback cannot take.
fmpy formats the message in a C proxy (fmpy/logging/<platform>/logging: logMessage) that
calls one Python logger for the whole process, the one its addLoggerProxy registered last.
fmpy.simulate_fmu(logger=...) registers its own and frees it when it returns, as does any
code whose callbacks die before the process: every FMU on that proxy, fmpy's default
callbacks' included, then calls freed memory when it logs, and the host dies of a
segmentation fault (tests/fmi/test_fmi2_log.py). A second registration also takes the first
one's messages.

So the master loads its own copy of fmpy's proxy library (another file: another load, with
its own logger slot), registers in it one logger that lives as long as the process, and tells
the callers apart by the componentEnvironment each LogRoute passes at instantiation. fmpy's
proxy is never touched.
"""

import ctypes
import itertools
import shutil
import tempfile
import threading
import weakref
from collections.abc import Callable
from ctypes import byref
from pathlib import Path

import fmpy
import fmpy.logging
from fmpy.fmi1 import calloc, free
from fmpy.fmi2 import (
    defaultCallbacks,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)

Listener = Callable[[bytes, int, bytes | None, bytes], None]
"""listener(instance name, fmi2Status, category, message): one formatted FMU message."""

_ROUTES: "weakref.WeakValueDictionary[int, LogRoute]" = weakref.WeakValueDictionary()
_ENVIRONMENTS = itertools.count(1)
_LOAD_LOCK = threading.Lock()
_PROXY: list[tuple[ctypes.CDLL, int]] = []
"""The private proxy library (kept loaded for the process) and the address of its logMessage."""


def _dispatch(environment, instance, status, category, message) -> None:
    route = _ROUTES.get(environment or 0)
    if route is not None:
        route.listener(instance, status, category, message)


_LOGGER = fmi2CallbackLoggerTYPE(_dispatch)
_ALLOCATE = fmi2CallbackAllocateMemoryTYPE(calloc)
_FREE = fmi2CallbackFreeMemoryTYPE(free)
"""The process's one logger and memory functions: module globals, never freed."""


def fmpy_proxy_library() -> Path:
    """fmpy's logger proxy library, as fmpy.logging loads it."""
    return Path(fmpy.logging.__file__).parent / fmpy.platform / f"logging{fmpy.sharedLibraryExtension}"


def fmpy_proxy() -> int | None:
    """The address of fmpy's own logMessage (its default callbacks' logger since fmpy.fmi2 loaded)."""
    return ctypes.cast(defaultCallbacks.logger, ctypes.c_void_p).value


def _load_copy(library: Path) -> ctypes.CDLL:
    """`library` loaded from a copy of the file in a temporary folder, so with static data of its
    own; the folder is removed once the copy is loaded (where the system allows it)."""
    folder = Path(tempfile.mkdtemp(prefix="trajmatch-fmi2-log-"))
    copy = folder / f"trajmatch_{library.name}"
    shutil.copyfile(library, copy)
    loaded = ctypes.CDLL(str(copy))
    shutil.rmtree(folder, ignore_errors=True)
    return loaded


def private_proxy() -> int:
    """The address of the private proxy's logMessage, its one logger _LOGGER (loaded once per
    process)."""
    with _LOAD_LOCK:
        if not _PROXY:
            library = _load_copy(fmpy_proxy_library())
            library.addLoggerProxy.argtypes = [ctypes.c_void_p]
            library.addLoggerProxy.restype = None
            probe = fmi2CallbackFunctions()
            probe.logger = _LOGGER
            library.addLoggerProxy(byref(probe))   # its slot: _LOGGER; probe.logger: its logMessage
            address = ctypes.cast(probe.logger, ctypes.c_void_p).value
            if address is None or address == fmpy_proxy():
                raise RuntimeError(f"{fmpy_proxy_library()}: its copy did not load apart from fmpy's own")
            _PROXY.append((library, address))
        return _PROXY[0][1]


class LogRoute:
    """fmi2CallbackFunctions (`callbacks`) whose FMUs' messages reach `listener`, formatted, while
    the route lives and is not closed; then they are dropped. Keep it as long as the instances
    made with its callbacks."""

    def __init__(self, listener: Listener):
        self.listener = listener
        self.environment = next(_ENVIRONMENTS)
        callbacks = fmi2CallbackFunctions()
        callbacks.logger = fmi2CallbackLoggerTYPE(private_proxy())
        callbacks.allocateMemory = _ALLOCATE
        callbacks.freeMemory = _FREE
        callbacks.componentEnvironment = self.environment
        self.callbacks = callbacks
        _ROUTES[self.environment] = self

    def close(self) -> None:
        """Its FMUs' messages are dropped from now on."""
        _ROUTES.pop(self.environment, None)
