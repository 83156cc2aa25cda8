"""The local cluster's workers come from a fork server on Linux, with the command's environment.

In a fresh process (the server is one per process): a first local cluster's worker is a fork
of the server (its parent is not the command), gets the command's environment with one BLAS
thread and no MALLOC_TRIM_THRESHOLD_, and flies as the serial evaluator does; after a variable
changes in the command, or the nanny's pre-spawn-environ is another, the next cluster's
workers are spawned (their parent is the command) and see it, as they did before the server.
"""

import json
import os
import subprocess
import sys

import pytest

from tests.conftest import ROOT

CHILD = r"""
import json, os, sys
import dask
from orchestrator.config.scenario import load_scenario
from orchestrator.engines import make_engine
from orchestrator.matching.cases import Case, CaseEvaluator

DESIGN = {"m": 14.996, "x_cm": 0.03, "Ixx": 0.7, "I": 6.2}


def seen():
    return {"pid": os.getpid(), "parent": os.getppid(), "probe": os.environ.get("TRAJMATCH_PROBE"),
            "pre": os.environ.get("TRAJMATCH_PRE"), "blas": os.environ.get("OPENBLAS_NUM_THREADS"),
            "trim": os.environ.get("MALLOC_TRIM_THRESHOLD_")}


def main():
    scenario = load_scenario(sys.argv[1])
    with CaseEvaluator(scenario, scenario.fmu) as evaluator:
        serial = repr(evaluator.evaluate_case(Case(design=DESIGN)).evaluation)
    clusters = []
    for step in ("first", "config", "variable"):
        if step == "variable":
            os.environ["TRAJMATCH_PROBE"] = "1"
        config = {"distributed.nanny.pre-spawn-environ.TRAJMATCH_PRE": "2"} if step == "config" else {}
        with dask.config.set(config), make_engine("dask", scenario, scenario.fmu, workers=1) as engine:
            (result,) = engine.map([DESIGN])
            clusters.append({"workers": list(engine.client.run(seen).values()), "same": repr(result) == serial})
    print(json.dumps({"command": os.getpid(), "clusters": clusters}))


if __name__ == "__main__":
    main()
"""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the fork server is used on Linux only")
def test_workers_are_forks_of_the_server_until_the_environment_changes(scenario_file, tmp_path):
    script = tmp_path / "child.py"
    script.write_text(CHILD)
    env = {k: v for k, v in os.environ.items() if k not in ("MALLOC_TRIM_THRESHOLD_", "TRAJMATCH_PROBE")}
    env["PYTHONPATH"] = str(ROOT)
    done = subprocess.run([sys.executable, str(script), str(scenario_file)], capture_output=True, text=True,
                          timeout=300, env=env, cwd=str(tmp_path))
    assert done.returncode == 0, done.stderr[-3000:]
    figures = json.loads(done.stdout.splitlines()[-1])
    command = figures["command"]
    (first,), (second,), (third,) = (c["workers"] for c in figures["clusters"])
    assert all(c["same"] for c in figures["clusters"])      # the same numbers as the serial evaluator
    assert first["parent"] != command                        # forked by the server
    assert first["probe"] is None and first["blas"] == "1" and first["trim"] is None
    assert second["parent"] == command and second["pre"] == "2"    # spawned: another pre-spawn-environ
    assert third["parent"] == command                        # spawned: the environment changed
    assert third["probe"] == "1" and third["blas"] == "1" and third["trim"] is None
