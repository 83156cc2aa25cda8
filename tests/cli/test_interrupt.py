"""Ctrl-C and SIGTERM during `trajmatch optimize`: real signals to a real process.

Each run is a short copy of the example (a higher stop altitude, 4 SLSQP
iterations per start, two spread starts: about 4 s). A stopped run must exit
128 + the signal, write the best point, the history and the CSV, and leave no
staging folder and no process of its own behind.
"""

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.process_group import assert_group_ended

TRAJMATCH = Path(sys.executable).with_name("trajmatch")
OUTPUTS = ("result.json", "trajectories.csv", "J_history.png", "channels.png")


@pytest.fixture(scope="module")
def short_scenario(scenario_file, tmp_path_factory) -> Path:
    text = scenario_file.read_text()
    text = text.replace("altitude_below_ft: 245000", "altitude_below_ft: 350000")
    text = re.sub(r"max_iterations: \d+", "max_iterations: 3", text)
    path = tmp_path_factory.mktemp("short") / "short.yaml"
    path.write_text(text)
    return path


class Run:
    """`trajmatch optimize` in its own session (its own process group), output to files."""

    def __init__(self, scenario: Path, out: Path, *extra: str):
        # the pythonfmu FMU: runs of about 4 s, so every delay below lands while the job computes
        self.out = out
        self.stdout, self.stderr = out.with_suffix(".stdout"), out.with_suffix(".stderr")
        env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
        with open(self.stdout, "w") as stdout, open(self.stderr, "w") as stderr:
            self.process = subprocess.Popen(
                [str(TRAJMATCH), "optimize", str(scenario), "-o", str(out), "--multistart", "2",
                 "--fmu", "python", *extra],
                stdout=stdout, stderr=stderr, env=env, start_new_session=True)

    def wait_for(self, condition, timeout: float = 60.0) -> None:
        deadline = time.monotonic() + timeout
        while not condition():
            assert self.process.poll() is None, f"exited before the signal: {self.read()}"
            assert time.monotonic() < deadline, f"timed out: {self.read()}"
            time.sleep(0.02)

    def staging_exists(self) -> bool:
        return any(self.out.parent.glob(f".{self.out.name}.partial-*"))

    def said(self, text: str, stream: str = "stderr") -> bool:
        return text in (self.stderr if stream == "stderr" else self.stdout).read_text()

    def send(self, signum: int, group: bool = False) -> None:
        if group:
            os.killpg(self.process.pid, signum)     # as a terminal's Ctrl-C: every process of the run
        else:
            self.process.send_signal(signum)

    def finish(self, timeout: float = 120.0) -> int:
        code = self.process.wait(timeout)
        assert_group_ended(self.process.pid)
        return code

    def read(self) -> str:
        return f"stdout:\n{self.stdout.read_text()}\nstderr:\n{self.stderr.read_text()[-3000:]}"


def _assert_stopped_cleanly(run: Run, code: int, expected: int) -> dict:
    assert code == expected, run.read()
    for name in OUTPUTS:
        assert (run.out / name).stat().st_size > 0, f"{name} missing\n{run.read()}"
    assert not list(run.out.parent.glob(f".{run.out.name}.*-*")), "a staging folder was left behind"
    assert "Traceback" not in run.stderr.read_text() and "fmi2Fatal" not in run.stderr.read_text()
    result = json.loads((run.out / "result.json").read_text())
    assert result["history"] and result["history"][0]["iteration"] == 0
    assert result["J"] == result["J"] and result["J"] <= result["J_initial"]     # finite, no worse
    return result


def test_ctrl_c_during_the_similarity_guess_writes_the_start(short_scenario, tmp_path):
    run = Run(short_scenario, tmp_path / "guess", "--quiet")
    run.wait_for(run.staging_exists)            # the job has started: target flight, similarity guess
    run.send(signal.SIGINT, group=True)
    result = _assert_stopped_cleanly(run, run.finish(), 130)
    assert result["status"] == "interrupted"
    assert [o["start"] for o in result["local_optima"]] == ["similarity"]


def test_ctrl_c_mid_gradient_keeps_the_best_point_and_the_history(short_scenario, tmp_path):
    run = Run(short_scenario, tmp_path / "mid")
    run.wait_for(lambda: run.said("SLSQP [spread 1]"))
    run.send(signal.SIGINT, group=True)
    result = _assert_stopped_cleanly(run, run.finish(), 130)
    assert result["status"] == "interrupted"
    assert [o["start"] for o in result["local_optima"]] == ["similarity", "spread 1"]
    assert result["J"] == min(o["J"] for o in result["local_optima"])


def test_ctrl_c_while_the_outputs_are_written_completes_them(short_scenario, tmp_path):
    run = Run(short_scenario, tmp_path / "final", "--quiet")
    run.wait_for(lambda: run.said("status:", "stdout"))     # printed before the CSV and plots
    run.send(signal.SIGINT, group=True)
    result = _assert_stopped_cleanly(run, run.finish(), 130)
    assert len(result["local_optima"]) == 3                  # the optimisation had finished
    assert (result["status"], result["stopped_during"]) == ("interrupted", "writing the outputs")
    assert "every step had finished: " in result["message"]


@pytest.mark.parametrize("engine", ["pool", "threads"])
def test_sigterm_stops_a_parallel_run_and_its_workers(short_scenario, tmp_path, engine):
    run = Run(short_scenario, tmp_path / "term", "--workers", "2", "--engine", engine)
    run.wait_for(lambda: run.said("SLSQP [spread 1]"))
    run.send(signal.SIGTERM)                                  # the parent only, as `kill PID` does
    result = _assert_stopped_cleanly(run, run.finish(), 143)
    assert result["status"] == "interrupted"


def test_ctrl_c_at_any_moment_is_never_lost(short_scenario, tmp_path):
    """Signals spread over the whole run (seconds after its job started), two runs at a
    time: each ends 130 with its outputs."""
    delays = (0.0, 0.9, 1.8, 2.7)
    for pair in range(0, len(delays), 2):
        runs = [(Run(short_scenario, tmp_path / f"any{pair + i}", "--quiet"), delay)
                for i, delay in enumerate(delays[pair:pair + 2])]
        for run, _delay in runs:
            run.wait_for(run.staging_exists)
        started = time.monotonic()
        for run, delay in runs:
            time.sleep(max(0.0, started + delay - time.monotonic()))
            assert run.process.poll() is None, f"finished before {delay} s: {run.read()}"
            run.send(signal.SIGINT, group=True)
        for run, _delay in runs:
            _assert_stopped_cleanly(run, run.finish(), 130)



@pytest.mark.parametrize("moment, step", [
    ("SLSQP [robust]", "the robust optimisation"),
    ("comparing the nominal and robust optima", "the comparison of the nominal and robust optima"),
])
def test_ctrl_c_in_the_robust_stage_is_recorded_as_an_interruption(short_scenario, tmp_path, moment, step):
    """optimize --robust 8 --workers 2, Ctrl-C while its robust stage runs (its SLSQP, then
    the comparison on fresh cases): exit 130 and a result.json that says interrupted, where."""
    run = Run(short_scenario, tmp_path / "robust", "--robust", "8", "--workers", "2", "--robust-check", "40")
    run.wait_for(lambda: run.said(moment), timeout=240)
    run.send(signal.SIGINT, group=True)
    result = _assert_stopped_cleanly(run, run.finish(), 130)
    assert (result["status"], result["stopped_during"]) == ("interrupted", step)
    assert result["robust"]["status"] == "interrupted"
    assert result["message"].startswith("interrupted (stop signal)")
    assert run.said(f"interrupted during {step}", "stdout")


def test_ctrl_c_during_identify_is_recorded_in_its_report(short_scenario, tmp_path):
    """identify's 2 n + 1 flights are not split: a Ctrl-C is honoured once they are done, and
    identifiability.json says so, as the exit code does."""
    out = tmp_path / "identify"
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    with open(out.with_suffix(".stderr"), "w") as stderr:
        process = subprocess.Popen([str(TRAJMATCH), "identify", str(short_scenario), "-o", str(out),
                                    "--fmu", "python"], stdout=subprocess.DEVNULL, stderr=stderr,
                                   env=env, start_new_session=True)
    deadline = time.monotonic() + 60
    while not any(out.parent.glob(f".{out.name}.partial-*")):
        assert process.poll() is None and time.monotonic() < deadline, out.with_suffix(".stderr").read_text()
        time.sleep(0.02)
    os.killpg(process.pid, signal.SIGINT)
    assert process.wait(120) == 130, out.with_suffix(".stderr").read_text()
    report = json.loads((out / "identifiability.json").read_text())
    assert report["status"] == "interrupted"
    assert report["identifiability"]["eigenvalues"]            # the report is whole
