"""The status a run ends with: one set of words for result.json, its schema, the CLI's exit code
and the API's results (docs/results.md; the convergence test: orchestrator.matching.optimality)."""

from enum import StrEnum


class RunStatus(StrEnum):
    """result.json's `status`. A member is the string itself (json writes it as such)."""

    OK = "ok"                     # simulate: the design was flown and scored
    COMPLETE = "complete"         # identify, rank-flights: the report was made
    FAILED = "failed"             # simulate: the design could not be flown; identify: no bounds (message says why)
    CONVERGED = "converged"       # optimize: the convergence test passed at the result
    STOPPED = "stopped"           # optimize: it ended by itself (a limit, no decrease) without passing it
    INTERRUPTED = "interrupted"   # a stop signal: the best point so far is the result (stopped_during)

    @property
    def finished(self) -> bool:
        """Ended by itself, its result whole: exit 0 (FAILED is 1, INTERRUPTED 128 + the signal)."""
        return self in (RunStatus.OK, RunStatus.COMPLETE, RunStatus.CONVERGED, RunStatus.STOPPED)
