"""trajmatch orchestrator: scenarios, the fmpy master, similarity analysis, SQP optimisation, CLI.

Importing it sets nothing in the process: the BLAS threads are chosen around the work
(orchestrator.blas)."""

__version__ = "0.1.0"
