"""Ctrl-C during `trajmatch robustness`, then --resume: real signals to a real process.

The run streams its rows (docs/scale.md): stopped by SIGINT to its process group (as a
terminal's Ctrl-C), it exits 130 with the rows done on disk and no robustness.json; the
same command with --resume computes only the samples missing and ends as one run would.
"""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

TRAJMATCH = Path(sys.executable).with_name("trajmatch")
SAMPLES = 1500


def _start(scenario_file: Path, out: Path, *extra: str) -> subprocess.Popen:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    with open(out.with_suffix(".stderr"), "w") as stderr, open(out.with_suffix(".stdout"), "w") as stdout:
        return subprocess.Popen([str(TRAJMATCH), "robustness", str(scenario_file), "-o", str(out),
                                 "--samples", str(SAMPLES), "--seed", "3", "--engine", "threads",
                                 "--workers", "2", *extra],
                                stdout=stdout, stderr=stderr, env=env, start_new_session=True)


def _rows(out: Path) -> int:
    path = out / "index.txt"
    return path.read_text().count("\n") if path.is_file() else 0


def test_ctrl_c_then_resume_completes_the_monte_carlo(scenario_file, tmp_path):
    out = tmp_path / "mc"
    process = _start(scenario_file, out)
    deadline = time.monotonic() + 120
    while _rows(out) < 100:
        assert process.poll() is None, out.with_suffix(".stderr").read_text()
        assert time.monotonic() < deadline, "no rows in time"
        time.sleep(0.02)
    os.killpg(process.pid, signal.SIGINT)
    assert process.wait(60) == 130, out.with_suffix(".stderr").read_text()
    said = out.with_suffix(".stdout").read_text() + out.with_suffix(".stderr").read_text()
    assert "add --resume to continue" in said and "Traceback" not in said
    done = _rows(out)
    assert 100 <= done < SAMPLES + 2 and not (out / "robustness.json").exists()

    process = _start(scenario_file, out, "--resume")
    assert process.wait(180) == 0, out.with_suffix(".stderr").read_text()
    stderr = out.with_suffix(".stderr").read_text()
    assert f"{SAMPLES + 2 - done} of {SAMPLES + 2} points to compute" in stderr
    summary = json.loads((out / "robustness.json").read_text())
    assert summary["status"] == "complete" and summary["ok"] + summary["failed"] == SAMPLES
    assert summary["already_done"] == done and summary["computed_now"] == SAMPLES + 2 - done
    keys = (out / "index.txt").read_text().split()
    assert len(keys) == len(set(keys)) == SAMPLES + 2
    assert summary["J"]["n"] == summary["ok"] and summary["epsilon"]["of"] == SAMPLES
