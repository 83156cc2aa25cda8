"""The serial engine: every case in this process, in order, on one CaseEvaluator."""

from ..matching.cases import CaseEvaluator
from .base import Engine
from .base import lean as _lean


class SerialEngine(Engine):
    """Cases in this process; the reference the parallel engines are checked against.

    owned: close the evaluator with the engine (else its creator closes it).
    """

    def __init__(self, evaluator: CaseEvaluator, *, owned: bool = False):
        self.evaluator = evaluator
        self.owned = owned
        self.workers = 1

    def describe(self) -> str:
        return "serial (this process)"

    def stream(self, items, batch: int | None = None, *, lean: bool = False, count: int | None = None):
        """In order (batch and count change nothing here); the evaluator is left under the
        scenario's own conditions (its creator may go on calling evaluate(), which scores
        against the current target)."""
        try:
            for key, case in items:
                result = self.evaluator.evaluate_case(case)
                yield key, _lean(result) if lean else result
        finally:
            self.evaluator.use_nominal()

    def close(self) -> None:
        if self.owned:
            self.evaluator.close()
