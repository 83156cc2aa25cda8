"""Where figures are drawn (orchestrator.report.drawing): here, or in one concurrent.futures
worker; a figure that fails costs that figure only and is named; a lost worker costs time."""

import json
import multiprocessing
import os
import time

import pytest

from orchestrator.cli import main
from orchestrator.errors import InputError
from orchestrator.report.drawing import INLINE_VARIABLE, Drawing, FigureError, Figures, command_workers

from . import drawing_tasks


def test_without_a_drawing_each_figure_is_drawn_here_when_asked(tmp_path):
    with Figures(None) as figures:
        figures.draw(drawing_tasks.write_text, tmp_path / "a.png", "x")
        assert (tmp_path / "a.png").read_text() == "x"        # at once, before the block ends
    with Drawing() as drawing:                                # workers=0: the same
        assert drawing.submit(drawing_tasks.write_text, tmp_path / "b.png", "y").result() == os.getpid()


def test_a_worker_draws_in_another_process_that_ignores_ctrl_c_and_ends_with_the_drawing(tmp_path):
    with Drawing(workers=1) as drawing:
        with Figures(drawing) as figures:
            figures.draw(drawing_tasks.write_text, tmp_path / "a.png", "drawn")
        task = drawing.submit(drawing_tasks.write_text, tmp_path / "b.png", "drawn")
        assert task.result() != os.getpid()
        assert drawing.submit(drawing_tasks.sigint_ignored).result()
    assert (tmp_path / "a.png").read_text() == (tmp_path / "b.png").read_text() == "drawn"
    assert not multiprocessing.active_children()              # the worker has ended


@pytest.mark.parametrize("workers", [0, 1])
def test_a_figure_that_fails_is_named_and_the_others_and_the_block_s_work_are_done(tmp_path, workers):
    with Drawing(workers) as drawing:
        with pytest.raises(FigureError) as raised, Figures(drawing) as figures:
            figures.draw(drawing_tasks.fail, tmp_path / "channels.png", "the channel views were empty")
            figures.draw(drawing_tasks.write_text, tmp_path / "flight.png", "still drawn")
            (tmp_path / "trajectories.csv").write_text("still written")
    error = raised.value
    assert isinstance(error, OSError) and error.filename == str(tmp_path / "channels.png")
    assert str(error).endswith("not drawn (channels.png: ValueError: the channel views were empty)")
    assert isinstance(error.__cause__, ValueError)
    assert (tmp_path / "flight.png").read_text() == "still drawn"
    assert (tmp_path / "trajectories.csv").read_text() == "still written"


def test_a_job_failing_for_another_reason_keeps_its_own_error(tmp_path):
    with pytest.raises(KeyError), Figures(None) as figures:
        figures.draw(drawing_tasks.fail, tmp_path / "channels.png", "also wrong")
        raise KeyError("the job's own error")


def test_a_killed_worker_costs_time_not_figures(tmp_path):
    """The worker dies (SIGKILL) drawing: that figure and those after it are drawn here."""
    with Drawing(workers=1) as drawing, Figures(drawing) as figures:
        figures.draw(drawing_tasks.die_unless, os.getpid(), tmp_path / "a.png")
        figures.draw(drawing_tasks.write_text, tmp_path / "b.png", "after")
    assert (tmp_path / "a.png").read_text() == f"written by {os.getpid()}"
    assert (tmp_path / "b.png").read_text() == "after"


def test_a_stalled_worker_is_killed_and_its_figures_drawn_here(tmp_path):
    """The worker never answers: after stalled_after s of waiting it is killed, its figure
    and the one queued behind it drawn here; the wait ends."""
    began = time.monotonic()
    with Drawing(workers=1, stalled_after=2.0) as drawing, Figures(drawing) as figures:
        figures.draw(drawing_tasks.stall_unless, os.getpid(), tmp_path / "a.png")
        figures.draw(drawing_tasks.write_text, tmp_path / "b.png", "queued behind")
    assert time.monotonic() - began < 60
    assert (tmp_path / "a.png").read_text() == f"written by {os.getpid()}"
    assert (tmp_path / "b.png").read_text() == "queued behind"
    assert not multiprocessing.active_children()


def test_a_figure_that_fails_in_the_command_keeps_result_json_and_says_which(tmp_path, scenario_file,
                                                                              monkeypatch, capsys):
    from orchestrator.report import experiment_outputs

    def broken(path, *_):
        raise ValueError("no channel to draw")

    monkeypatch.setenv(INLINE_VARIABLE, "inline")              # drawn here, where the patch applies
    monkeypatch.setattr(experiment_outputs, "channel_figure", broken)
    out = tmp_path / "out"
    assert main(["optimize", str(scenario_file), "-o", str(out), "--quiet"]) == 1
    message = capsys.readouterr().err
    assert "channels.png: not drawn (channels.png: ValueError: no channel to draw)" in message
    kept = next(tmp_path.glob("out.kept-*"))
    assert kept.name in message and not out.exists()
    assert json.loads((kept / "result.json").read_text())["J"] > 0
    assert {"flight.png", "J_history.png", "trajectories.csv"} <= {p.name for p in kept.iterdir()}


def test_trajmatch_draw_sets_the_worker(monkeypatch):
    monkeypatch.delenv(INLINE_VARIABLE, raising=False)
    assert command_workers() == (1 if (os.cpu_count() or 1) >= 2 else 0)
    for told, workers in (("inline", 0), ("0", 0), ("1", 1), (" Inline ", 0)):
        monkeypatch.setenv(INLINE_VARIABLE, told)
        assert command_workers() == workers
    monkeypatch.setenv(INLINE_VARIABLE, "x" * 1_000_000)
    with pytest.raises(InputError) as raised:
        command_workers()
    message = str(raised.value)
    assert len(message) < 300 and message.startswith("environment: TRAJMATCH_DRAW = 'xxx")
    assert message.endswith("xxx': expected inline, 0 or 1 (figure workers)")


def test_a_bad_trajmatch_draw_is_bad_input_of_the_command(tmp_path, scenario_file, monkeypatch, capsys):
    monkeypatch.setenv(INLINE_VARIABLE, "-1")
    assert main(["optimize", str(scenario_file), "-o", str(tmp_path / "out")]) == 2
    error = capsys.readouterr().err
    assert "TRAJMATCH_DRAW = '-1'" in error and "Traceback" not in error
    assert not (tmp_path / "out").exists()
