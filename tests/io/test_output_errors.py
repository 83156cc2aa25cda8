"""Output folders that cannot be written: a clear message and exit 1, nothing computed lost.

The read-only and full disks are small tmpfs mounts (root only; each is unmounted
after its test).
"""

import multiprocessing
import os
import re
import subprocess
from contextlib import contextmanager
from pathlib import Path

import pytest

from orchestrator.cli import main
from orchestrator.errors import OutputError
from orchestrator.io.output_folder import OutputFolder
from orchestrator.io.replace_guard import write_marker


@contextmanager
def tmpfs(folder: Path, options: str):
    folder.mkdir(parents=True, exist_ok=True)
    done = subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(folder)],
                          capture_output=True, text=True)
    if done.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here (needs root): {done.stderr.strip()}")
    try:
        yield folder
    finally:
        subprocess.run(["umount", "-l", str(folder)], check=True)


def test_an_output_below_a_file_is_a_clean_failure(scenario_file, tmp_path, capsys):
    (tmp_path / "FILE").write_text("")
    assert main(["simulate", str(scenario_file), "-o", str(tmp_path / "FILE" / "sub")]) == 1
    err = capsys.readouterr().err
    assert f"failed: {tmp_path / 'FILE'}: File exists" in err and "Traceback" not in err


def test_a_read_only_folder_is_a_clean_failure(scenario_file, tmp_path, capsys):
    with tmpfs(tmp_path / "ro", "size=64k,ro") as folder:
        assert main(["simulate", str(scenario_file), "-o", str(folder / "out")]) == 1
    err = capsys.readouterr().err
    assert "Read-only file system" in err and str(folder) in err and "Traceback" not in err


def test_a_full_disk_keeps_the_printed_result_and_what_was_written(scenario_file, tmp_path, capsys):
    text = re.sub(r"max_iterations: \d+", "max_iterations: 1", scenario_file.read_text())
    scenario = tmp_path / "one_iteration.yaml"
    scenario.write_text(text)
    with tmpfs(tmp_path / "full", "size=64k") as folder:
        assert main(["optimize", str(scenario), "-o", str(folder / "out"), "--quiet"]) == 1
        printed = capsys.readouterr()
        kept = [p for p in folder.iterdir() if p.name.startswith("out.kept-")]
        assert len(kept) == 1 and any(kept[0].iterdir())
        assert not (folder / "out").exists() and not list(folder.glob(".out.*"))
    assert "optimum" in printed.out and re.search(r"^J .*\d", printed.out, re.M)    # the numbers
    assert "status: stopped (the iteration limit (1) was reached" in printed.out
    assert "No space left on device" in printed.err and f"what was written is in {kept[0]}" in printed.err


def test_stale_staging_of_dead_runs_is_removed(tmp_path):
    dead = subprocess.Popen(["true"])
    dead.wait()
    stale = [tmp_path / f".out.partial-{dead.pid}", tmp_path / f".other.old-{dead.pid}"]
    for path in stale:
        path.mkdir()
        write_marker(path)                                   # trajmatch's staging folders
        (path / "trajectories.csv").write_text("t\n")
    file = tmp_path / f".result.json.partial-{dead.pid}"    # a file: never swept (no marker inside)
    file.write_text("{")
    live = tmp_path / f".busy.partial-{os.getppid()}"      # a live process's staging stays
    live.mkdir()
    write_marker(live)
    with OutputFolder(tmp_path / "out") as out:
        out.write_json("x.json", {})
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([live.name, file.name, "out"])


def _commit(path: str, writer: int, barrier, results) -> None:
    try:
        folder = OutputFolder(path, force=True)
        for name in ("a.txt", "b.txt"):
            folder.file(name).write_text(f"{writer}\n")
        barrier.wait()
        folder.commit()
        results.put((writer, "ok"))
    except OutputError as error:
        results.put((writer, str(error)))
    except Exception as error:         # what the test is about: nothing else may escape
        results.put((writer, f"UNHANDLED {type(error).__name__}: {error}"))


def test_racing_commits_lose_nothing_and_replace_nothing_by_half(tmp_path):
    context = multiprocessing.get_context("fork")
    target = tmp_path / "out"
    conflicts = 0
    for round_ in range(400):          # 40 rounds at least; on a loaded machine more, until a race
        if round_ >= 40 and conflicts:
            break
        barrier, results = context.Barrier(3), context.Queue()
        workers = [context.Process(target=_commit, args=(str(target), w, barrier, results)) for w in (1, 2, 3)]
        for worker in workers:
            worker.start()
        outcomes = dict(results.get(timeout=30) for _ in workers)
        for worker in workers:
            worker.join()
        assert not [o for o in outcomes.values() if o.startswith("UNHANDLED")], outcomes
        contents = {(target / n).read_text() for n in ("a.txt", "b.txt")}
        assert len(contents) == 1                                  # one writer's folder, whole
        for writer, outcome in outcomes.items():
            if outcome != "ok":
                conflicts += 1
                kept = Path(outcome.rsplit("what was written is in ", 1)[1])
                assert {(kept / n).read_text() for n in ("a.txt", "b.txt")} == {f"{writer}\n"}
        assert not list(tmp_path.glob(".out.*"))
        for extra in tmp_path.glob("out.kept-*"):
            subprocess.run(["rm", "-rf", str(extra)], check=True)
    assert conflicts > 0, "no race happened: the test did not test anything"


def _commit_new(path: str, writer: int, barrier, results) -> None:
    """A run without --force into a folder that does not exist yet."""
    try:
        folder = OutputFolder(path)
        folder.file("a.txt").write_text(f"{writer}\n")
        barrier.wait()
        folder.commit()
        results.put((writer, "ok"))
    except OutputError as error:
        results.put((writer, str(error)))
    except Exception as error:
        results.put((writer, f"UNHANDLED {type(error).__name__}: {error}"))


def test_without_force_a_racing_run_never_replaces_another_runs_folder(tmp_path):
    """Two runs without --force into one new OUTDIR: the first to commit keeps it, the
    other's outputs are kept aside (before, the second replaced the first's folder)."""
    context = multiprocessing.get_context("fork")
    target = tmp_path / "out"
    for _round in range(20):
        barrier, results = context.Barrier(2), context.Queue()
        workers = [context.Process(target=_commit_new, args=(str(target), w, barrier, results)) for w in (1, 2)]
        for worker in workers:
            worker.start()
        outcomes = dict(results.get(timeout=30) for _ in workers)
        for worker in workers:
            worker.join()
        assert sorted(o == "ok" for o in outcomes.values()) == [False, True], outcomes
        winner = next(w for w, o in outcomes.items() if o == "ok")
        assert (target / "a.txt").read_text() == f"{winner}\n"
        loser, message = next((w, o) for w, o in outcomes.items() if o != "ok")
        kept = Path(message.rsplit("what was written is in ", 1)[1])
        assert (kept / "a.txt").read_text() == f"{loser}\n"
        subprocess.run(["rm", "-rf", str(target), str(kept)], check=True)
