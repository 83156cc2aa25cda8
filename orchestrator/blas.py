"""One BLAS thread per trajmatch process, chosen before numpy loads its BLAS library.

trajmatch parallelises whole trajectories (threads, a process pool, Dask). A BLAS library
that also spreads its products over the cores competes with them for the same cores, and
it changes the answers: scipy's SLSQP, given the same numbers, took other steps with two
OpenBLAS threads than with one (the example scenario: 96 trajectory evaluations against 86,
optima equal to 1e-8), so an optimisation's path depended on the core count of the machine.

`one_blas_thread` sets each library's thread-count variable to 1 unless the user has set
it; the package's __init__ calls it, so every process that imports orchestrator before
numpy (the CLI, its figure workers, process-pool and Dask workers, which also inherit the
environment) computes with one BLAS thread. A user's own value is kept: results may then
depend on it.
"""

import os
import sys

BLAS_THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "VECLIB_MAXIMUM_THREADS")
"""OpenBLAS (numpy's and scipy's wheels), OpenMP builds, MKL, Apple Accelerate."""


def one_blas_thread() -> bool:
    """Set every BLAS_THREAD_VARIABLES entry the environment lacks to "1". False when numpy
    is already imported: its BLAS has read the environment, and this process keeps its
    threads (children started from here still get one)."""
    for name in BLAS_THREAD_VARIABLES:
        os.environ.setdefault(name, "1")
    return "numpy" not in sys.modules
