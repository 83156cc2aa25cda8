"""One BLAS thread in every trajmatch process (orchestrator.blas), tested in fresh interpreters:
the variables are set before numpy loads, a user's own value is kept, and the example
optimisation no longer depends on how many threads OpenBLAS would start (on a machine with
two or more cores, SLSQP took 96 evaluations with OpenBLAS's default and 86 with one)."""

import json
import os
import subprocess
import sys
from pathlib import Path

from orchestrator.blas import BLAS_THREAD_VARIABLES

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "models" / "scenarios" / "example.yaml"
PROBE = Path(__file__).with_name("blas_probe.py")


def _environment(**values: str) -> dict[str, str]:
    """This environment without any BLAS thread variable, plus `values`."""
    return {**{k: v for k, v in os.environ.items() if k not in BLAS_THREAD_VARIABLES}, **values}


def _python(code_or_script: list[str], env: dict[str, str]) -> str:
    done = subprocess.run([sys.executable, *code_or_script], capture_output=True, text=True, env=env,
                          cwd=ROOT, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    return done.stdout


def test_importing_orchestrator_sets_one_thread_and_keeps_a_users_value():
    code = ("import os, sys; import orchestrator; from orchestrator.blas import BLAS_THREAD_VARIABLES as V; "
            "print([os.environ[n] for n in V], 'numpy' in sys.modules)")
    assert _python(["-c", code], _environment()).split() == ["['1',", "'1',", "'1',", "'1']", "False"]
    kept = _python(["-c", code], _environment(OPENBLAS_NUM_THREADS="3"))
    assert kept.startswith("['3', '1', '1', '1']")


def test_the_example_optimisation_is_the_same_whatever_openblas_would_choose(native_fmu_path):
    default = json.loads(_python([str(PROBE), str(EXAMPLE)], _environment()))
    one = json.loads(_python([str(PROBE), str(EXAMPLE)], _environment(OPENBLAS_NUM_THREADS="1")))
    assert default["variables"]["OPENBLAS_NUM_THREADS"] == "1"
    assert default == one
