"""What the long commands (surface, robustness) share: FMU, engine, score columns, the loop.

Computing only: progress goes through a callback, nothing prints.
"""

import hashlib
import json
import math
from dataclasses import dataclass
from pathlib import Path

from rv6dof.frames import STATE_NAMES

from .cases import CaseResult, SerialCaseEngine
from .config import DESIGN_PARAMETERS, Scenario
from .errors import InputError
from .fmu_build import DEFAULT_FMU, ensure_fmu, fmu_sha256
from .streaming import RunFolder
from .jobs import prepare_fmu  # noqa: F401  (re-exported for surface and robustness)

SCORE_COLUMNS = (["status", "J", "epsilon"] + [f"J_{n}" for n in STATE_NAMES]
                 + [f"epsilon_{n}" for n in STATE_NAMES] + ["message"])


@dataclass(frozen=True)
class EngineChoice:
    """Where the cases run: serial (this process), a local Dask cluster, or an existing one."""

    kind: str = "dask"              # dask | serial
    workers: int | None = None      # local cluster size (default: one per core)
    scheduler: str | None = None    # tcp://HOST:PORT of an existing cluster

    def open(self, scenario: Scenario, fmu: Path):
        if self.kind == "serial":
            return SerialCaseEngine(scenario, fmu)
        from .dask_engine import DaskEngine

        return DaskEngine(scenario, fmu, workers=self.workers, scheduler=self.scheduler)


def identity(scenario: Scenario, fmu: Path) -> dict:
    """What ties a run folder to its inputs (compared on resume; no paths, so a moved
    project resumes): the scenario file's hash, a hash of what it and its vehicle
    files say, and the FMU's hash."""
    content = {"components": {n: c.parameters for n, c in scenario.components.items()},
               "initial_state": vars(scenario.initial_state), "environment": scenario.environment,
               "experiment": vars(scenario.experiment), "objective": vars(scenario.objective),
               "optimization": repr(scenario.optimization)}
    text = json.dumps(content, sort_keys=True, default=str)
    return {"scenario_sha256": scenario.sha256,
            "scenario_content_sha256": hashlib.sha256(text.encode()).hexdigest(),
            "fmu_sha256": fmu_sha256(fmu)}


def result_design(path) -> dict:
    """The design (m, x_cm, Ixx, I) of a trajmatch result.json (optimize or simulate)."""
    path = Path(path)
    try:
        data = json.loads(path.read_text())
        parameters = data.get("parameters") or data.get("design")
        return {k: float(parameters[k]) for k in DESIGN_PARAMETERS}
    except FileNotFoundError:
        raise InputError(path, ["file not found"]) from None
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as error:
        raise InputError(path, [f"parameters: not a trajmatch result.json ({error})"]) from None


def candidate_design(scenario: Scenario) -> dict:
    parameters = scenario.fmu_parameters(scenario.objective.candidate)
    return {k: float(parameters[k]) for k in DESIGN_PARAMETERS}


def score_row(result: CaseResult) -> dict:
    e = result.evaluation
    row = {"status": result.status, "J": e.J, "epsilon": e.epsilon, "message": e.message}
    row.update({f"J_{n}": v for n, v in zip(STATE_NAMES, e.J_channels)})
    row.update({f"epsilon_{n}": v for n, v in zip(STATE_NAMES, e.epsilon_channels)})
    return row


def number(text: str) -> float:
    """A CSV cell back to its float (empty: nan)."""
    return float(text) if text not in ("", None) else math.nan


@dataclass
class RunCounts:
    total: int
    already: int = 0
    computed: int = 0
    failed: int = 0
    errors: int = 0


def run_points(folder: RunFolder, engine_choice: EngineChoice, scenario: Scenario, fmu: Path,
               points: list, on_start=None, on_point=None) -> RunCounts:
    """Compute the points of `points` ((key, Case, row) triples) that the folder lacks.

    Each finished point's row (row + its scores) is appended to the folder at
    once. on_start(engine, counts) before the first point; on_point(key,
    CaseResult, counts) after each. No engine starts when nothing is missing.
    """
    missing = [(key, case, row) for key, case, row in points if key not in folder.done]
    counts = RunCounts(total=len(points), already=len(points) - len(missing))
    if not missing:
        return counts
    rows = {key: row for key, _case, row in missing}
    with engine_choice.open(scenario, fmu) as engine:
        if on_start:
            on_start(engine, counts)
        for key, result in engine.stream([(key, case) for key, case, _row in missing]):
            folder.append({**rows[key], **score_row(result)})
            counts.computed += 1
            counts.failed += result.status == "failed"
            counts.errors += result.status == "error"
            if on_point:
                on_point(key, result, counts)
    return counts
