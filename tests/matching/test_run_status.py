"""One set of status words (orchestrator.matching.status.RunStatus) for result.json, its schema,
the exit code and the API. Before, the schema and api.py listed `max_iterations`, which no run
has said since the convergence test landed, and the CLI's exit rule kept its own list."""

import json

from orchestrator.cli.app import outcome_code
from orchestrator.matching.status import RunStatus
from tests.conftest import ROOT


class _NoSignal:
    requested, exit_code = False, 0


def test_the_schema_lists_exactly_the_statuses():
    schema = json.loads((ROOT / "docs" / "result.schema.json").read_text())
    assert schema["properties"]["status"]["enum"] == [s.value for s in RunStatus]


def test_the_exit_code_follows_the_status():
    codes = {s.value: outcome_code(s, _NoSignal()) for s in RunStatus}
    assert codes == {"ok": 0, "complete": 0, "converged": 0, "stopped": 0, "failed": 1, "interrupted": 130}
    assert outcome_code("max_iterations", _NoSignal()) == 1       # not a status: never a success


def test_a_status_is_its_string_in_json():
    assert json.dumps({"status": RunStatus.CONVERGED}) == '{"status": "converged"}'
    assert f"{RunStatus.STOPPED}" == "stopped"
