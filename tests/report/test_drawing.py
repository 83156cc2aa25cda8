"""The figure workers (orchestrator.report.drawing), with real worker processes."""

import os
import signal
import time

import pytest

from orchestrator.errors import InputError
from orchestrator.report import drawing as drawing_module
from orchestrator.report.drawing import (
    FORKS_WORKERS,
    INLINE_VARIABLE,
    Drawing,
    Figures,
    cpu_ticks,
    idle_cores_between,
    idle_workers,
    workers_told,
)

from . import drawing_tasks


def test_tasks_run_in_worker_processes_and_write_their_files(tmp_path):
    with Drawing(workers=2) as drawing, Figures(drawing) as figures:
        for k in range(4):
            figures.draw(drawing_tasks.write_text, tmp_path / f"{k}.txt", f"file {k}")
    assert [(tmp_path / f"{k}.txt").read_text() for k in range(4)] == [f"file {k}" for k in range(4)]


def test_the_work_is_done_by_other_processes_two_at_once():
    with Drawing(workers=2) as drawing:
        tasks = [drawing.submit(drawing_tasks.interval, 0.5) for _ in range(2)]
        (pid_a, start_a, end_a), (pid_b, start_b, end_b) = (task.future.result() for task in tasks)
    assert os.getpid() not in (pid_a, pid_b) and pid_a != pid_b
    assert max(start_a, start_b) < min(end_a, end_b)     # the two sleeps overlapped


def test_inline_when_asked(tmp_path, monkeypatch):
    monkeypatch.setenv(INLINE_VARIABLE, "inline")
    with Drawing() as drawing:
        task = drawing.submit(drawing_tasks.write_text, tmp_path / "a", "x")
        assert task.future.done()             # run when submitted, here
    assert task.future.result() == str(os.getpid())


def test_a_task_printing_to_stdout_does_not_break_the_replies(tmp_path):
    with Drawing(workers=1) as drawing, Figures(drawing) as figures:
        figures.draw(drawing_tasks.chatty, tmp_path / "a")
        figures.draw(drawing_tasks.write_text, tmp_path / "b", "after")
    assert (tmp_path / "a").read_text() == "written" and (tmp_path / "b").read_text() == "after"


def test_a_task_error_reaches_the_job_with_its_type_and_message(tmp_path):
    with Drawing(workers=1) as drawing:
        figures = Figures(drawing)
        figures.draw(drawing_tasks.fail, "the channel views were empty")
        figures.draw(drawing_tasks.write_text, tmp_path / "b", "still written")
        with pytest.raises(ValueError, match="the channel views were empty"):
            figures.wait()
    assert (tmp_path / "b").read_text() == "still written"


def test_a_killed_worker_costs_time_not_output(tmp_path):
    """The worker dies (SIGKILL) in its task: the task is run again in this process and the
    tasks queued behind it too; nothing is missing."""
    with Drawing(workers=1) as drawing, Figures(drawing) as figures:
        figures.draw(drawing_tasks.die_unless, os.getpid(), tmp_path / "a")
        figures.draw(drawing_tasks.write_text, tmp_path / "b", "queued behind")
    assert (tmp_path / "a").read_text() == f"written by {os.getpid()}"
    assert (tmp_path / "b").read_text() == "queued behind"


def test_workers_ignore_sigint_and_finish_their_task(tmp_path):
    with Drawing(workers=1) as drawing:
        pid = drawing.submit(drawing_tasks.own_pid).future.result()
        task = drawing.submit(drawing_tasks.slow_write, tmp_path / "a", 0.5)
        time.sleep(0.1)
        os.kill(pid, signal.SIGINT)
        assert task.future.result() == pid
    assert (tmp_path / "a").read_text() == "done"


def test_no_worker_outlives_the_drawing():
    with Drawing(workers=2) as drawing:
        pids = {drawing.submit(drawing_tasks.slow_write, os.devnull, 0.2).future.result() for _ in range(2)}
        pids |= {drawing.submit(drawing_tasks.own_pid).future.result() for _ in range(4)}
    for pid in pids:
        with pytest.raises(ProcessLookupError):
            os.kill(pid, 0)


def test_tasks_submitted_after_every_worker_died_run_here(tmp_path):
    """Once no worker is left, a new task runs in this process (it once waited for ever)."""
    with Drawing(workers=1) as drawing:
        Figures(drawing).draw(drawing_tasks.die_unless, os.getpid(), tmp_path / "a")
        lost = drawing.submit(drawing_tasks.die_unless, os.getpid(), tmp_path / "b")
        lost.future.exception(timeout=60)       # the worker has gone (or this ran here)
        task = drawing.submit(drawing_tasks.write_text, tmp_path / "c", "after")
        assert task.future.result(timeout=60) == str(os.getpid())


def test_a_ctrl_c_to_the_command_s_process_group_does_not_reach_the_workers(tmp_path):
    with Drawing(workers=1) as drawing:
        pid = drawing.submit(drawing_tasks.own_pid).future.result()
        assert os.getpgid(pid) != os.getpgid(0)


def test_trajmatch_draw_sets_the_number_of_workers(monkeypatch):
    monkeypatch.delenv(INLINE_VARIABLE, raising=False)
    assert workers_told() is None                       # the Drawing decides
    monkeypatch.setenv(INLINE_VARIABLE, "1")
    assert workers_told() == 1
    monkeypatch.setenv(INLINE_VARIABLE, "inline")
    assert workers_told() == 0
    monkeypatch.setenv(INLINE_VARIABLE, "many")
    with pytest.raises(InputError, match="TRAJMATCH_DRAW = 'many': expected inline or a number"):
        workers_told()


def test_a_bad_trajmatch_draw_is_bad_input_of_the_command(tmp_path, scenario_file):
    import subprocess
    import sys
    from pathlib import Path

    done = subprocess.run([str(Path(sys.executable).with_name("trajmatch")), "optimize", str(scenario_file),
                           "-o", str(tmp_path / "out")], env={**os.environ, INLINE_VARIABLE: "-1"},
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 2 and "TRAJMATCH_DRAW = '-1'" in done.stderr and "Traceback" not in done.stderr
    assert not (tmp_path / "out").exists()


def test_one_worker_per_idle_core_at_most_two():
    assert idle_workers(cores=2, load=0.1) == 1          # the command takes the other core
    assert idle_workers(cores=2, load=1.2) == 0          # a busy machine: draw inline
    assert idle_workers(cores=4, load=0.4) == 2
    assert idle_workers(cores=16, load=3.0) == 2
    assert idle_workers(cores=1, load=0.0) == 0


def test_an_error_that_cannot_be_rebuilt_here_is_reported_not_waited_for(tmp_path):
    """The worker's reply holds an exception whose class cannot be rebuilt from its args:
    the task fails with a message saying so (it once left the task unanswered), and the
    worker goes on with the next task."""
    with Drawing(workers=1) as drawing:
        task = drawing.submit(drawing_tasks.fail_oddly)
        with pytest.raises(RuntimeError, match="reply could not be read: TypeError"):
            task.future.result(timeout=60)
        after = drawing.submit(drawing_tasks.write_text, tmp_path / "b", "next")
        assert after.future.result(timeout=60) != str(os.getpid())


def test_idle_cores_are_measured_between_two_readings(tmp_path):
    stat = tmp_path / "stat"
    stat.write_text("cpu  100 0 50 800 50 0 0 0 0 0\ncpu0 1 2 3 4 5 6 7 8 9 10\n")
    first = cpu_ticks(str(stat))
    assert first == (850, 1000)
    # 100 ticks later on 2 cores: 50 of them idle, i.e. one core busy (the command), one idle
    assert idle_cores_between(first, (900, 1100), cores=2) == 1.0
    assert idle_cores_between(first, (855, 1100), cores=2) == pytest.approx(0.1)
    assert idle_cores_between(first, (851, 1010), cores=2) is None      # too short to say
    assert cpu_ticks(str(tmp_path / "missing")) is None
    assert cpu_ticks() is not None if os.path.exists("/proc/stat") else cpu_ticks() is None


@pytest.mark.skipif(not FORKS_WORKERS, reason="workers are forked from the first on Linux only")
def test_the_second_worker_is_forked_from_the_first_once_warm_and_prepared():
    """One interpreter starts; the other worker is its child, forked after the warm-up and
    the preparations, so it has matplotlib and what was prepared without doing either."""
    with Drawing(workers=2, prepare=((drawing_tasks.remember, ("made ahead",), {}),)) as drawing:
        tasks = [drawing.submit(drawing_tasks.what_this_worker_has, 1.0) for _ in range(2)]
        seen = {pid: (parent, prepared, has_matplotlib)        # both busy at once: both answer
                for pid, parent, prepared, has_matplotlib in (task.future.result() for task in tasks)}
    assert len(seen) == 2
    first = next(pid for pid, (parent, _, _) in seen.items() if parent == os.getpid())
    second = next(pid for pid in seen if pid != first)
    assert seen[second][0] == first
    assert all(prepared == ["made ahead"] and has_matplotlib for _, prepared, has_matplotlib in seen.values())


def test_a_killed_second_worker_costs_time_not_output(tmp_path):
    """Each task kills whichever worker runs it (SIGKILL), the forked one too: every file is
    written all the same, by this process."""
    with Drawing(workers=2) as drawing, Figures(drawing) as figures:
        for k in range(4):
            figures.draw(drawing_tasks.die_unless, os.getpid(), tmp_path / f"{k}")
    assert all((tmp_path / f"{k}").read_text() == f"written by {os.getpid()}" for k in range(4))


def test_a_worker_started_at_once_is_kept_only_on_idle_cores(monkeypatch):
    """The first worker's own CPU counts as idle: 45 of the 50 busy ticks were its start-up."""
    monkeypatch.setattr(drawing_module, "SINCE_IMPORT", (850, 1000))
    monkeypatch.setattr(drawing_module, "cpu_ticks", lambda: (855, 1100))
    assert idle_workers(cores=2) == 0                   # 0.1 core idle: draw here
    assert idle_workers(cores=2, ours=45) == 1          # the command's core busy, the other its worker's


def test_a_busy_machine_ends_the_worker_started_at_once(monkeypatch, tmp_path):
    monkeypatch.delenv(INLINE_VARIABLE, raising=False)
    monkeypatch.setattr(drawing_module, "idle_workers", lambda **_: 0)
    with Drawing() as drawing:
        started = drawing._workers[0].process
        task = drawing.submit(drawing_tasks.write_text, tmp_path / "a", "x")
        assert task.future.result() == str(os.getpid())            # drawn here
        assert started.poll() is not None                          # and the worker ended


@pytest.mark.skipif(not FORKS_WORKERS, reason="workers are forked from the first on Linux only")
def test_one_idle_core_keeps_two_forked_workers(monkeypatch):
    monkeypatch.delenv(INLINE_VARIABLE, raising=False)
    monkeypatch.setattr(drawing_module, "idle_workers", lambda **_: 1)
    with Drawing() as drawing:
        tasks = [drawing.submit(drawing_tasks.interval, 0.5) for _ in range(2)]
        assert len({task.future.result()[0] for task in tasks}) == 2


@pytest.mark.skipif(not FORKS_WORKERS, reason="workers are forked from the first on Linux only")
def test_a_worker_that_will_not_end_is_killed_with_its_group(tmp_path, monkeypatch):
    """The first worker blocks SIGTERM in a long task: closing waits FORKED_EXIT_S, then kills
    its process group, the forked worker with it; nothing is left."""
    monkeypatch.setattr(drawing_module, "FORKED_EXIT_S", 0.5)
    marker = tmp_path / "started"
    drawing = Drawing(workers=2)
    drawing.submit(drawing_tasks.deaf_to_sigterm, marker, 60.0)         # the first task: the first worker's
    deadline = time.monotonic() + 60
    while not marker.exists() and time.monotonic() < deadline:
        time.sleep(0.05)
    first = int(marker.read_text())
    forked, parent, _, _ = drawing.submit(drawing_tasks.what_this_worker_has).future.result(timeout=60)
    assert parent == first
    started = time.monotonic()
    drawing.close()
    assert 0.5 <= time.monotonic() - started < 10        # it waited, then killed
    assert _ended(first)
    deadline = time.monotonic() + 10                    # the forked worker's SIGKILL lands meanwhile
    while not _ended(forked) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert _ended(forked)


def _ended(pid: int) -> bool:
    """No such process, or only its exit status left (a zombie its new parent has not reaped)."""
    try:
        with open(f"/proc/{pid}/stat") as handle:
            return handle.read().rsplit(")", 1)[1].split()[0] == "Z"
    except FileNotFoundError:
        return True


def test_a_drawing_given_no_task_closes_at_once():
    """Closed before any task (a job that failed early): no channel waits for a first task
    that never comes, prepared or not."""
    import threading

    channels = []

    def open_and_close():
        with Drawing(workers=2):
            pass
        with Drawing(workers=2, prepare=()) as drawing:
            time.sleep(0.5)             # warm and forked by now, or about to be
            channels.append(len(drawing._channels))
        channels.append("closed")

    closing = threading.Thread(target=open_and_close, daemon=True)
    closing.start()
    closing.join(timeout=30)
    assert channels == [2, "closed"]    # (a wait for ever fails here instead of hanging the suite)
