"""Run in a fresh interpreter by test_blas_threads.py: the example optimisation (similarity
start, one worker) under orchestrator.runtime.blas.one_blas_thread, as the API runs its work, printed
as JSON with every number's repr, the BLAS variables seen, and each BLAS library's thread
count before, during and after the work. numpy is imported first, as a user's program would:
its BLAS has started with the machine's default by the time trajmatch is imported."""

import json
import os
import sys
from pathlib import Path

import numpy  # noqa: F401
import threadpoolctl

# isort: split

from orchestrator.config.scenario import load_scenario
from orchestrator.engines import make_engine
from orchestrator.jobs import scenario_fmu
from orchestrator.matching.cases import CaseEvaluator
from orchestrator.matching.design_space import DesignSpace
from orchestrator.matching.optimize import Settings, optimise
from orchestrator.matching.similarity import guess_for
from orchestrator.runtime.blas import BLAS_THREAD_VARIABLES, one_blas_thread


def threads() -> dict[str, int]:
    """BLAS library file name -> its thread count now."""
    return {Path(i["filepath"]).name: i["num_threads"] for i in threadpoolctl.threadpool_info()}


before = threads()
scenario = load_scenario(Path(sys.argv[1]))
fmu = scenario_fmu(scenario)
space = DesignSpace.for_scenario(scenario)
with one_blas_thread():
    during = threads()
    with CaseEvaluator(scenario, fmu) as evaluator:
        guess = guess_for(scenario, evaluator, space)
        engine = make_engine("serial", scenario, fmu, workers=1, evaluator=evaluator)
        result = optimise(space, engine, [("similarity", guess.design)], Settings.of(scenario.optimization))
    during_end = threads()
print(json.dumps({"J": repr(result.best.J), "evaluations": result.evaluations,
                  "design": {k: repr(v) for k, v in result.best.design.items()},
                  "variables": {name: os.environ.get(name) for name in BLAS_THREAD_VARIABLES},
                  "threads": {"before": before, "during": during, "during_end": during_end, "after": threads()}}))
