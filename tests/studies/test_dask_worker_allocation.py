"""A local Dask cluster's worker allocates as the command's own process does.

Dask's nanny set MALLOC_TRIM_THRESHOLD_=65536 in each worker's environment (and the
command's); glibc then keeps its mmap threshold at 128 kB, so every flight's record was
mapped afresh and unmapped when freed: ~185 minor page faults per case of the example in a
worker against ~12 in a thread, 20-30 % more CPU per case. Measured here in real processes:
a fresh command-like process starts the engine's own local cluster (one worker) and flies
the same cases on a thread of its own and in the worker.
"""

import json
import os
import subprocess
import sys

from tests.conftest import ROOT

CASES = 24
CHILD = r"""
import json, os, resource, sys, threading
from orchestrator.config.scenario import load_scenario
from orchestrator.engines.dask_cluster import DaskEngine, _plugin
from orchestrator.matching.experiments import case_evaluator
from orchestrator.studies.robustness import sample_points


def faults(cases, evaluate):
    before = resource.getrusage(resource.RUSAGE_THREAD).ru_minflt
    for case in cases:
        evaluate(case)
    return (resource.getrusage(resource.RUSAGE_THREAD).ru_minflt - before) / len(cases)


def in_worker(name, cases):
    plugin = _plugin(name)
    plugin.evaluate(cases[:2])                         # the evaluator built, its buffers warm
    return {"faults": faults(cases[2:], lambda case: plugin.evaluate([case], True)),
            "variable": os.environ.get("MALLOC_TRIM_THRESHOLD_")}


def main():
    scenario = load_scenario(sys.argv[1])
    design = scenario.design(scenario.objective.candidate)
    cases = [case for _key, case, _row in sample_points(scenario.robustness_section(), scenario, design,
                                                        range(int(sys.argv[2]) + 2), 0)]
    evaluator = case_evaluator(scenario, scenario.fmu)
    evaluator.evaluate_case(cases[0])
    thread = {}
    worker = threading.Thread(target=lambda: thread.update(faults=faults(cases[2:], evaluator.evaluate_case)))
    worker.start()
    worker.join()
    evaluator.close()
    with DaskEngine(scenario, scenario.fmu, workers=1) as engine:
        dask = engine.client.submit(in_worker, engine.name, cases, pure=False).result()
    print(json.dumps({"thread": thread["faults"], "worker": dask["faults"], "worker_variable": dask["variable"],
                      "command_variable": os.environ.get("MALLOC_TRIM_THRESHOLD_")}))


if __name__ == "__main__":
    main()
"""


def test_a_local_cluster_worker_maps_no_fresh_pages_per_case(scenario_file, tmp_path):
    script = tmp_path / "child.py"
    script.write_text(CHILD)
    env = {k: v for k, v in os.environ.items() if k != "MALLOC_TRIM_THRESHOLD_"}     # as a fresh command's
    env["PYTHONPATH"] = str(ROOT)
    done = subprocess.run([sys.executable, str(script), str(scenario_file), str(CASES)], capture_output=True,
                          text=True, timeout=300, env=env, cwd=str(ROOT))
    assert done.returncode == 0, done.stderr[-3000:]
    figures = json.loads(done.stdout.splitlines()[-1])
    # before: ~185 faults per case in the worker, ~12 on the thread
    assert figures["worker"] < figures["thread"] + 40, figures
    assert figures["worker_variable"] is None and figures["command_variable"] is None
