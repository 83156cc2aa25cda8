"""trajmatch orchestrator: scenarios, the fmpy master, similarity analysis, SQP optimisation, CLI."""

from .blas import one_blas_thread

one_blas_thread()      # before anything imports numpy: results independent of the core count

__version__ = "0.1.0"
