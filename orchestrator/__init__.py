"""trajmatch orchestrator: scenarios, the fmpy master, similarity analysis, SQP optimisation, CLI."""

__version__ = "0.1.0"
