"""One BLAS thread for trajmatch's work, none of it left in the caller's process
(orchestrator.runtime.blas), tested in fresh interpreters whose environment sets no BLAS variable:
importing changes nothing, the example optimisation no longer depends on how many threads
OpenBLAS would start (on a machine with two or more cores, SLSQP took 96 evaluations with
OpenBLAS's default and 86 with one; 84 against 85 today), and the caller's thread counts are
its own again after the work."""

import json
import os
import subprocess
import sys
import threading
from pathlib import Path

import pytest
from threadpoolctl import threadpool_info, threadpool_limits

from orchestrator.runtime.blas import BLAS_THREAD_VARIABLES, one_blas_thread, one_blas_thread_process

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "models" / "scenarios" / "example.yaml"
PROBE = Path(__file__).with_name("blas_probe.py")
TRAJMATCH = Path(sys.executable).with_name("trajmatch")

MULTICORE = (os.cpu_count() or 1) > 1
"""OpenBLAS's default is then more than one thread: "unchanged" is not the trivial 1 == 1."""


def _environment(**values: str) -> dict[str, str]:
    """This environment without any BLAS thread variable, plus `values`."""
    return {**{k: v for k, v in os.environ.items() if k not in BLAS_THREAD_VARIABLES}, **values}


def _python(code_or_script: list[str], env: dict[str, str] | None = None) -> str:
    done = subprocess.run([sys.executable, *code_or_script], capture_output=True, text=True,
                          env=_environment() if env is None else env, cwd=ROOT, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    return done.stdout


THREADS = ("import json, os, sys; from pathlib import Path; import threadpoolctl\n"
           "def threads():\n"
           "    return {Path(i['filepath']).name: i['num_threads'] for i in threadpoolctl.threadpool_info()}\n")
"""Code for a fresh interpreter: threads(), each loaded BLAS library's file name -> its thread count."""


def test_importing_trajmatch_changes_nothing_in_the_process():
    code = THREADS + ("import numpy; before, environment = threads(), dict(os.environ)\n"
                      "import trajmatch, orchestrator, orchestrator.cli, orchestrator.runtime.blas\n"
                      "print(json.dumps([before, threads(), environment == dict(os.environ)]))")
    before, after, same_environment = json.loads(_python(["-c", code]))
    assert before and after == before and same_environment
    if MULTICORE:
        assert min(before.values()) > 1


def test_numpy_loaded_by_importing_trajmatch_keeps_its_default():
    first = json.loads(_python(["-c", THREADS + "import numpy; print(json.dumps(threads()))"]))
    later = THREADS + ("import trajmatch, orchestrator.cli; import numpy\n"
                       "print(json.dumps([threads(), [os.environ.get(n) for n in sys.argv[1:]]]))")
    threads, variables = json.loads(_python(["-c", later, *BLAS_THREAD_VARIABLES]))
    assert threads == first and variables == [None] * len(BLAS_THREAD_VARIABLES)


def _probe(**variables: str) -> dict:
    return json.loads(_python([str(PROBE), str(EXAMPLE)], _environment(**variables)))


def test_the_example_optimisation_is_the_same_whatever_openblas_would_choose(native_fmu_path):
    default, one = _probe(), _probe(OPENBLAS_NUM_THREADS="1")
    for run, told in ((default, None), (one, "1")):
        threads = run.pop("threads")
        assert len(threads["during"]) >= 2, threads         # numpy's and scipy's (SLSQP's) OpenBLAS
        assert set(threads["during"].values()) == set(threads["during_end"].values()) == {1}, threads
        assert all(threads["after"][name] == count for name, count in threads["before"].items()), threads
        assert run.pop("variables") == {name: told if name == "OPENBLAS_NUM_THREADS" else None
                                        for name in BLAS_THREAD_VARIABLES}
    assert default == one


SIMULATE = THREADS + """import numpy
before, environment = threads(), dict(os.environ)
import trajmatch
from orchestrator.matching.evaluation import Evaluator
flown, seen = Evaluator.evaluate_flown, []
def evaluate_flown(self, design):
    seen.append(threads())
    return flown(self, design)
Evaluator.evaluate_flown = evaluate_flown
result = trajmatch.simulate(trajmatch.EXAMPLE_SCENARIO)
print(json.dumps({"before": before, "after": threads(), "during": seen, "ok": result.ok,
                  "same_environment": environment == dict(os.environ)}))
"""


@pytest.fixture(scope="module")
def simulated(native_fmu_path) -> dict:
    """A user's program: numpy, then trajmatch.simulate of the example; the BLAS thread counts
    before, while the candidate flies and after."""
    return json.loads(_python(["-c", SIMULATE]))


def test_a_users_threads_are_the_same_after_simulate(simulated):
    before, after = simulated["before"], simulated["after"]
    assert simulated["ok"] and simulated["same_environment"]
    assert len(after) >= 2 and all(after[name] == count for name, count in before.items()), simulated
    assert set(after.values()) == set(before.values()), simulated     # scipy's, loaded by the work: its default
    if MULTICORE:
        assert min(before.values()) > 1


def test_simulate_flies_on_one_blas_thread(simulated):
    assert simulated["during"] and all(set(seen.values()) == {1} for seen in simulated["during"]), simulated


def _optimize(command: list[str], out: Path, env: dict[str, str]) -> dict:
    done = subprocess.run(command, capture_output=True, text=True, env=env, cwd=ROOT, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    summary = json.loads((out / "result.json").read_text())
    return {key: summary[key] for key in ("J", "evaluations", "iterations", "parameters", "status")}


@pytest.mark.slow
def test_the_command_is_the_same_whatever_the_environment_says(native_fmu_path, tmp_path):
    """The console command (the variables, set as it starts) and main(argv) called from Python
    (one_blas_thread), against a run that OPENBLAS_NUM_THREADS=1 holds to one thread anyway."""
    runs = {}
    for told in ("1", "2"):
        out = tmp_path / f"console-{told}"
        runs[told] = _optimize([str(TRAJMATCH), "optimize", str(EXAMPLE), "-o", str(out), "--quiet"], out,
                               _environment(OPENBLAS_NUM_THREADS=told))
    out = tmp_path / "python"
    code = THREADS + ("import numpy; before, environment = threads(), dict(os.environ)\n"
                      "from orchestrator.cli import main\n"
                      "assert main(['optimize', sys.argv[1], '-o', sys.argv[2], '--quiet']) == 0\n"
                      "after = threads(); assert all(after[n] == c for n, c in before.items()), (before, after)\n"
                      "assert environment == dict(os.environ)\n")
    runs["python"] = _optimize([sys.executable, "-c", code, str(EXAMPLE), str(out)], out, _environment())
    assert runs["2"] == runs["1"] and runs["python"] == runs["1"]


# -- the mechanism, in this process ---------------------------------------------------------

def _counts() -> set[int]:
    return {i["num_threads"] for i in threadpool_info()}


@pytest.fixture
def two_threads():
    """A caller's own setting: two threads in every BLAS library (numpy's and scipy's loaded)."""
    import scipy.linalg  # noqa: F401

    with threadpool_limits(limits=2):
        yield _counts()


def test_work_that_nests_or_raises_leaves_the_callers_threads(two_threads):
    with pytest.raises(RuntimeError):
        with one_blas_thread():
            with one_blas_thread():
                assert _counts() == {1}
            assert _counts() == {1}
            raise RuntimeError("the work failed")
    assert _counts() == two_threads


def test_work_in_two_threads_at_once_keeps_one_thread_until_the_last_leaves(two_threads):
    entered, first_left, seen = threading.Event(), threading.Event(), []

    def second():
        with one_blas_thread():
            entered.set()
            first_left.wait(10)
            seen.append(_counts())

    worker = threading.Thread(target=second)
    with one_blas_thread():
        worker.start()
        assert entered.wait(10)
    first_left.set()
    worker.join(10)
    assert seen == [{1}] and _counts() == two_threads


def test_the_variables_the_work_sets_are_undone(monkeypatch):
    """A local Dask cluster's nanny sets three of them in the process that starts it."""
    monkeypatch.delenv("OMP_NUM_THREADS", raising=False)
    monkeypatch.setenv("MKL_NUM_THREADS", "3")
    with one_blas_thread():
        os.environ.update(OMP_NUM_THREADS="1", MKL_NUM_THREADS="1")
    assert "OMP_NUM_THREADS" not in os.environ and os.environ["MKL_NUM_THREADS"] == "3"


def _worker_threads() -> tuple[dict, dict]:
    """In a pool worker: scipy's BLAS loaded after the initializer, then every library's count."""
    import scipy.linalg  # noqa: F401

    return ({Path(i["filepath"]).name: i["num_threads"] for i in threadpool_info()},
            {name: os.environ.get(name) for name in BLAS_THREAD_VARIABLES})


def _numpy_then_one_thread() -> None:
    """As orchestrator.engines.pool's initializer would: numpy is loaded by then."""
    import numpy  # noqa: F401

    one_blas_thread_process()


def test_a_pool_worker_initialised_with_one_blas_thread_process_runs_one_thread():
    code = ("import json, multiprocessing, os\n"
            "from tests.matching import test_blas_threads as t\n"
            "if __name__ == '__main__':\n"
            "    environment = dict(os.environ)\n"
            "    with multiprocessing.get_context('spawn').Pool(1, initializer=t._numpy_then_one_thread) as pool:\n"
            "        threads, variables = pool.apply(t._worker_threads)\n"
            "    print(json.dumps([threads, variables, environment == dict(os.environ)]))\n")
    threads, variables, same_environment = json.loads(_python(["-c", code]))
    assert len(threads) >= 2 and set(threads.values()) == {1}, threads
    assert variables == dict.fromkeys(BLAS_THREAD_VARIABLES, "1") and same_environment
