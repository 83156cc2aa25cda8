"""trajmatch orchestrator: scenarios, the fmpy master, similarity analysis, SQP optimisation, CLI.

Importing it sets nothing in the process: the BLAS threads are chosen around the work
(orchestrator.runtime.blas)."""

__version__ = "0.2.0"
"""The one version: the distribution's (pyproject.toml reads it) and every FMU's modelDescription."""
