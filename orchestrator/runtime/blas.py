"""One BLAS thread for trajmatch's work, and none of its settings left in the caller's process.

trajmatch parallelises whole trajectories (threads, a process pool, Dask). A BLAS library
that also spreads its products over the cores competes with them for the same cores, and
it changes the answers: scipy's SLSQP, given the same numbers, took other steps with two
OpenBLAS threads than with one (the example scenario: 96 trajectory evaluations against 86,
optima equal to 1e-8), so an optimisation's path depended on the core count of the machine.
The steps are scipy's: its own OpenBLAS (scipy.libs), not numpy's, decides them.

Importing trajmatch changes nothing: the thread counts are set around the work, in one of
two ways.
- `one_blas_thread()`, a context manager and decorator, for work in a process that is not
  trajmatch's own (the API's functions, `orchestrator.cli.main(argv)` called from Python):
  threadpoolctl holds numpy's and scipy's BLAS libraries (loaded first) to one thread, and
  the caller's thread counts and variables come back when the work ends.
- `one_blas_thread_process()` for a process that is trajmatch's own (the console command, a
  process-pool worker): the variables, set to 1 in its environment, hold the libraries it
  loads later and every child it starts (figure, pool and Dask workers); threadpoolctl holds
  those already loaded.
Either way the work runs one thread whatever the environment says, so its results do not
depend on the user's setting either. Distributed's nanny also sets OMP_NUM_THREADS,
MKL_NUM_THREADS and OPENBLAS_NUM_THREADS to 1, in the process that starts a local cluster
(distributed.nanny.pre-spawn-environ): its Dask workers get one thread from it.

threadpoolctl controls OpenBLAS, MKL, BLIS and OpenMP, not Apple's Accelerate: numpy and
scipy built on Accelerate keep their threads under `one_blas_thread()` (VECLIB_MAXIMUM_THREADS
holds them only when set before they load, as the console command does).
"""

import os
import sys
import threading
from contextlib import contextmanager

BLAS_THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "VECLIB_MAXIMUM_THREADS")
"""OpenBLAS (numpy's and scipy's wheels), OpenMP builds, MKL, Apple Accelerate."""


class _Work:
    """What one_blas_thread holds while work runs. Thread counts belong to the process, so work
    that nests or runs in several threads at once shares one limit: the first to enter sets it,
    the last to leave restores the caller's counts and variables."""

    def __init__(self) -> None:
        self.lock = threading.Lock()
        self.inside = 0
        self.limiter = None
        self.variables: dict[str, str | None] = {}

    def enter(self) -> None:
        with self.lock:
            if self.inside == 0:
                # numpy's and scipy's BLAS libraries load with these: one loaded during the
                # work would escape the limit, and SLSQP's steps are scipy's
                import numpy  # noqa: F401
                import scipy.linalg  # noqa: F401
                from threadpoolctl import threadpool_limits

                self.variables = {name: os.environ.get(name) for name in BLAS_THREAD_VARIABLES}
                _release_openblas()
                self.limiter = threadpool_limits(limits=1)
            self.inside += 1

    def leave(self) -> None:
        with self.lock:
            self.inside -= 1
            if self.inside == 0 and self.limiter is not None:
                _release_openblas()
                self.limiter.restore_original_limits()
                _release_openblas()
                self.limiter = None
                for name, value in self.variables.items():     # a local Dask cluster's nanny sets three
                    if value is None:
                        os.environ.pop(name, None)
                    else:
                        os.environ[name] = value


_WORK = _Work()     # one per process, as the thread pools it limits


@contextmanager
def one_blas_thread():
    """Run the block (or, as `@one_blas_thread()`, the function) with every BLAS library of this
    process at one thread; afterwards the thread counts and the BLAS_THREAD_VARIABLES are the
    caller's again. The first entry imports numpy and scipy.linalg (0.4 s when neither is yet)."""
    _WORK.enter()
    try:
        yield
    finally:
        _WORK.leave()


def one_blas_thread_process() -> None:
    """One BLAS thread for the rest of a process that is trajmatch's own (the console command,
    a pool worker): BLAS_THREAD_VARIABLES set to 1 for the libraries it loads later and the
    children it starts, and threadpoolctl for those loaded already (none before numpy, so the
    console command does without it). Never in a user's process: nothing is restored."""
    os.environ.update(dict.fromkeys(BLAS_THREAD_VARIABLES, "1"))
    if "numpy" in sys.modules:
        from threadpoolctl import threadpool_limits

        _release_openblas()
        threadpool_limits(limits=1)


def _release_openblas() -> None:
    """threadpoolctl 3.8 lets only one thread, the first to set it, size OpenBLAS's pool (the
    others' calls do nothing): free it, so that this one can set or restore it."""
    import threadpoolctl

    release = getattr(getattr(threadpoolctl, "OpenBLASController", None), "clear_controlling_thread", None)
    if release is not None:
        release(force=True)
