"""What the studies (surface, robustness) share: run identity, score columns, the point loop.

Computing only: progress goes through callbacks, nothing prints.
"""

import hashlib
import json
import math
from dataclasses import dataclass
from pathlib import Path

from rv6dof.frames import STATE_NAMES

from ..builds.package import fmu_sha256
from ..config.scenario import Scenario
from ..engines import EngineChoice, open_engine
from ..io.run_folder import RunFolder
from ..matching.cases import CaseResult
from ..matching.experiments import ExperimentSet

SCORE_COLUMNS = (["status", "J", "epsilon"] + [f"J_{n}" for n in STATE_NAMES]
                 + [f"epsilon_{n}" for n in STATE_NAMES] + ["message"])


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


def run_info(scenario: Scenario, folder: RunFolder, engine: EngineChoice) -> dict:
    """The summary entries every study states: hashes, paths, the engine."""
    return {"fmu_sha256": folder.parameters["fmu_sha256"], "config_sha256": scenario.sha256,
            "config": str(scenario.source), "engine": engine.kind, "output": str(folder.path)}


def score_row(result: CaseResult) -> dict:
    e = result.evaluation
    row = {"status": result.status, "J": e.J, "epsilon": e.epsilon, "message": e.message}
    row.update({f"J_{n}": v for n, v in zip(STATE_NAMES, e.J_channels, strict=False)})
    row.update({f"epsilon_{n}": v for n, v in zip(STATE_NAMES, e.epsilon_channels, strict=False)})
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
    with open_engine(engine_choice, scenario, fmu) as engine:
        if on_start:
            on_start(engine, counts)
        items = [(key, case) for key, case, _row in missing]
        stream = (ExperimentSet(engine, scenario) if scenario.experiments else engine).stream(items)
        for key, result in stream:
            folder.append({**rows[key], **score_row(result)})
            counts.computed += 1
            counts.failed += result.status == "failed"
            counts.errors += result.status == "error"
            if on_point:
                on_point(key, result, counts)
    return counts
