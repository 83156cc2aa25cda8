"""Figure workers that stall, a command that is killed, a home matplotlib cannot write, a bad
TRAJMATCH_DRAW: real commands, workers and signals (orchestrator.report.drawing)."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from orchestrator.errors import InputError
from orchestrator.report.drawing import INLINE_VARIABLE, workers_told

from .test_drawing import _ended

ROOT = Path(__file__).resolve().parents[2]
STALLED_AFTER_S = 3.0
"""The stall timeout the commands below give their Drawing (the task itself takes 1 s)."""
COMMAND = """
import json
import sys
from pathlib import Path
from orchestrator.interrupt import stop_on_signals
from orchestrator.report.drawing import Drawing, Figures
from tests.report import drawing_tasks

folder = Path(sys.argv[1])
with stop_on_signals() as stop, Drawing(workers=1, **json.loads(sys.argv[2])) as drawing:
    with Figures(drawing) as figures:
        figures.draw(drawing_tasks.write_slowly, folder / "worker", folder / "figure.png", 1.0)
print(stop.signal)
"""
"""A command drawing one figure (1 s) in one worker (the Drawing's options: JSON, argv[2]),
recording SIGINT and SIGTERM as the CLI does."""

TWO_WORKERS = """
from orchestrator.report.drawing import Drawing
from tests.report import drawing_tasks

with Drawing(workers=2) as drawing:
    tasks = [drawing.submit(drawing_tasks.what_this_worker_has, 1.0) for _ in range(2)]
    print(*(task.future.result()[0] for task in tasks))
"""
"""A command whose two workers draw at once; it prints their pids."""


def _start(folder: Path, options: dict, stderr=subprocess.PIPE) -> tuple[subprocess.Popen, int]:
    """(the command, its worker's pid once the worker has begun the figure)."""
    command = subprocess.Popen([sys.executable, "-c", COMMAND, str(folder), json.dumps(options)], cwd=ROOT,
                               stdout=subprocess.PIPE, stderr=stderr, text=True)
    marker, deadline = folder / "worker", time.monotonic() + 60
    while not marker.exists():
        assert time.monotonic() < deadline and command.poll() is None, "the worker never began its task"
        time.sleep(0.02)
    return command, int(marker.read_text())


def _kill(pid: int) -> None:
    """SIGKILL `pid` unless it has ended (a test that failed leaves no stopped worker)."""
    if not _ended(pid):
        os.kill(pid, signal.SIGKILL)


def _wait_ended(pid: int, seconds: float = 30) -> bool:
    deadline = time.monotonic() + seconds
    while not _ended(pid) and time.monotonic() < deadline:
        time.sleep(0.05)
    return _ended(pid)


@pytest.mark.parametrize("stop", [signal.SIGINT, signal.SIGTERM])
def test_a_stopped_worker_is_killed_and_its_figure_drawn_by_the_command(tmp_path, stop):
    """SIGSTOP of the worker in its task, then a stop signal to the command: the command's
    wait ends after the stall timeout (it once waited for ever, deaf to both signals), the
    worker is killed, the figure is drawn by the command, and the signal is recorded."""
    command, worker = _start(tmp_path, {"stalled_after": STALLED_AFTER_S})
    try:
        os.kill(worker, signal.SIGSTOP)
        os.kill(command.pid, stop)
        started = time.monotonic()
        out, err = command.communicate(timeout=60)
        waited = time.monotonic() - started
    finally:
        command.kill()
        _kill(worker)
    assert command.returncode == 0, err
    assert out.split() == [str(int(stop))]
    assert waited < STALLED_AFTER_S + 20
    assert (tmp_path / "figure.png").read_text() == f"written by {command.pid}"
    assert _ended(worker)


def test_a_worker_whose_command_was_killed_ends_quietly(tmp_path):
    """SIGKILL of the command while its worker draws: the worker finishes its file (whole,
    under its name) and ends without a traceback (it once printed BrokenPipeError's)."""
    stderr = tmp_path / "stderr.txt"
    with open(stderr, "w") as handle:
        command, worker = _start(tmp_path, {}, stderr=handle)       # the worker inherits the command's stderr
    try:
        command.kill()
        command.wait(timeout=60)
        assert _wait_ended(worker)
    finally:
        _kill(worker)
    assert "Traceback" not in stderr.read_text() and "Error" not in stderr.read_text()
    assert (tmp_path / "figure.png").read_text() == f"written by {worker}"
    assert not [p.name for p in tmp_path.iterdir() if ".partial-" in p.name]


def test_workers_leave_no_matplotlib_folder_behind(tmp_path):
    """HOME that cannot be written (under a regular file: root ignores permissions) and no
    MPLCONFIGDIR: matplotlib makes itself a temporary folder in each worker, which it only
    removes at an exit a worker never makes; a Drawing with two workers leaves none in TMPDIR."""
    (tmp_path / "file").write_text("not a folder")
    temporary = tmp_path / "tmp"
    temporary.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("MPLCONFIGDIR", "XDG_CONFIG_HOME", "XDG_CACHE_HOME")}
    env |= {"HOME": str(tmp_path / "file" / "home"), "TMPDIR": str(temporary)}
    done = subprocess.run([sys.executable, "-c", TWO_WORKERS], cwd=ROOT, env=env, capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 0, done.stderr
    assert len(set(done.stdout.split())) == 2           # both workers drew (each had matplotlib up)
    assert "Matplotlib created a temporary cache directory" in done.stderr
    assert not list(temporary.iterdir())


def test_a_long_bad_trajmatch_draw_is_quoted_short(monkeypatch):
    monkeypatch.setenv(INLINE_VARIABLE, "x" * 1_000_000)
    with pytest.raises(InputError) as raised:
        workers_told()
    message = str(raised.value)
    assert len(message) < 300
    assert message.startswith("environment: TRAJMATCH_DRAW = 'xxx")
    assert message.endswith("xxx': expected inline or a number of figure workers, 0 to 4")
