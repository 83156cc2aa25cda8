"""Run in a fresh interpreter by test_blas_threads.py: the example optimisation (similarity
start, one worker), printed as JSON with every number's repr, and the BLAS variables seen.
No numpy import precedes orchestrator's own (its __init__ pins the BLAS threads)."""

import json
import os
import sys
from pathlib import Path

from orchestrator.blas import BLAS_THREAD_VARIABLES
from orchestrator.config.scenario import load_scenario
from orchestrator.engines import make_engine
from orchestrator.jobs import scenario_fmu
from orchestrator.matching.cases import CaseEvaluator
from orchestrator.matching.design_space import DesignSpace
from orchestrator.matching.optimize import optimise, solver_options
from orchestrator.matching.similarity import guess_for

scenario = load_scenario(Path(sys.argv[1]))
fmu = scenario_fmu(scenario)
space = DesignSpace.for_scenario(scenario)
with CaseEvaluator(scenario, fmu) as evaluator:
    guess = guess_for(scenario, evaluator, space)
    engine = make_engine("serial", scenario, fmu, workers=1, evaluator=evaluator)
    result = optimise(space, engine, [("similarity", guess.design)], **solver_options(scenario.optimization))
print(json.dumps({"J": repr(result.best.J), "evaluations": result.evaluations,
                  "design": {k: repr(v) for k, v in result.best.design.items()},
                  "variables": {name: os.environ.get(name) for name in BLAS_THREAD_VARIABLES}}))
