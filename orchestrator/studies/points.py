"""What the studies (surface, robustness) share: run identity, score columns, the point loop.

Computing only: progress goes through callbacks, nothing prints.
"""

import hashlib
import itertools
import json
import math
from collections.abc import Iterable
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


EXPERIMENT_BLOCK = 4096
"""Cases handed to ExperimentSet.stream at once (it takes a list: each case flown in every
experiment, then stacked); the run's memory holds this many, whatever its length."""


def run_points(folder: RunFolder, engine_choice: EngineChoice, scenario: Scenario, fmu: Path,
               points: Iterable, counts: RunCounts, on_start=None, on_point=None, on_row=None) -> RunCounts:
    """Compute `points`, (key, Case, row) triples the folder lacks, read as the engine takes them.

    Each finished point's row (row + its scores) is appended to the folder at once and its
    cells, as written, handed to on_row(cells) (as a resume hands the folder's).
    on_start(engine, counts) before the first point; on_point(key, CaseResult, counts)
    after each. No engine starts when there is no point. Memory: the
    rows of the chunks in flight (orchestrator.engines.base.window_for), never the run's.
    """
    points = iter(points)
    first = next(points, None)
    if first is None:
        return counts
    rows: dict = {}

    def items(chunk):
        for key, case, row in chunk:
            rows[key] = row
            yield key, case

    with open_engine(engine_choice, scenario, fmu) as engine:
        if on_start:
            on_start(engine, counts)
        left = counts.total - counts.already
        everything = itertools.chain([first], points)
        if scenario.experiments:
            stream = itertools.chain.from_iterable(
                ExperimentSet(engine, scenario).stream(list(items(block)))
                for block in iter(lambda: list(itertools.islice(everything, EXPERIMENT_BLOCK)), []))
        else:
            stream = engine.stream(items(everything), lean=True, count=left)
        for key, result in stream:
            row = {**rows.pop(key), **score_row(result)}
            cells = folder.append(row)
            counts.computed += 1
            counts.failed += result.status == "failed"
            counts.errors += result.status == "error"
            if on_row:
                on_row(cells)
            if on_point:
                on_point(key, result, counts)
    return counts
