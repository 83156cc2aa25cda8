"""The fork server of a local Dask cluster's worker processes (Linux).

By default Dask starts each worker process with `spawn`: a new interpreter that imports
distributed, numpy and trajmatch (0.5-0.6 s of CPU each) and, when the cluster stops,
tears all of it down again (0.3-0.45 s each: the interpreter's finalisation, which the
cluster's close waits for). On Linux the local cluster's workers come instead from a
`forkserver` started here: one process, started before the command itself imports
distributed (so the two imports overlap), imports those modules once; each worker is a
fork of it and, as every forked child of multiprocessing, ends with os._exit after the
worker has closed (its plugins torn down, its folder removed), without the finalisation.

What a worker inherits is the same as a spawned one's: the server starts with the
command's environment plus WORKER_ENVIRONMENT (the nanny's pre-spawn-environ, which it
would put into the command's environment a moment later anyway), and the working folder
and sys.path come with each process (multiprocessing's preparation data). A cluster
whose spawned workers would get another environment than the server's (a variable set or
changed since, in a process that runs several; a pre-spawn-environ of the user's Dask
configuration) gets spawned workers, as does a worker the nanny restarts after the
cluster's start; so does any platform but Linux.
"""

import multiprocessing
import multiprocessing.forkserver
import os
import sys
import threading

from ..runtime.interrupt import signals_blocked

WORKER_MODULES = ("__main__", "distributed", "orchestrator.engines.dask_cluster")
"""What the server imports once for every worker (`__main__`: the command's script, as a
spawned worker would import it)."""
WORKER_ENVIRONMENT = {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
                      "PYTHONHASHSEED": "6640"}
"""The local cluster's pre-spawn-environ (orchestrator.engines.dask_cluster): Dask's default
less MALLOC_TRIM_THRESHOLD_, and the hash seed the nanny adds. A variable already in the
command's environment keeps its value, as the nanny keeps it."""

_LOCK = threading.Lock()
_started_with: dict[str, str] | None = None
"""The environment this process started the server with (None: not started here)."""


def available() -> bool:
    return sys.platform.startswith("linux") and "forkserver" in multiprocessing.get_all_start_methods()


def environment(wanted: dict | None = None) -> dict[str, str]:
    """What the nanny puts into this process's environment before it starts a worker, for a
    pre-spawn-environ `wanted` (default WORKER_ENVIRONMENT), as distributed.nanny does: a
    value already set is kept, None unsets nothing, and a hash seed unset or 0 becomes 6640."""
    wanted = WORKER_ENVIRONMENT if wanted is None else wanted
    applied = {name: os.environ.get(name, str(value)) for name, value in wanted.items() if value is not None}
    if applied.get("PYTHONHASHSEED") in (None, "0"):
        applied["PYTHONHASHSEED"] = "6640"
    return applied


def start() -> None:
    """Start the server unless this process has: it imports WORKER_MODULES in its own process
    while this one goes on. SIGINT and SIGTERM stay blocked in it and its forks until a worker
    ignores interrupts (orchestrator.engines.dask_cluster.dask_setup), as in a spawned worker."""
    global _started_with
    if not available():
        return
    with _LOCK:
        if _started_with is not None:
            return
        os.environ.update(environment())
        multiprocessing.get_context("forkserver").set_forkserver_preload(list(WORKER_MODULES))
        with signals_blocked():
            multiprocessing.forkserver.ensure_running()
        _started_with = dict(os.environ)


def start_method(pre_spawn: dict) -> str:
    """How a local cluster whose nanny's pre-spawn-environ is `pre_spawn` starts its workers
    now: forkserver when this process's server runs with the environment a spawned worker
    would get, else spawn (Dask's default)."""
    if not available():
        return "spawn"
    start()
    with _LOCK:
        current = {**os.environ, **environment(pre_spawn)}
        return "forkserver" if current == _started_with else "spawn"
