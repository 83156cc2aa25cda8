"""Run folders that persist while a run goes: append, recover, resume (orchestrator.io.run_folder)."""

import pytest

from orchestrator.errors import InputError
from orchestrator.io.run_folder import INDEX_FILE, POINTS_FILE, RunFolder, read_points

COLUMNS = ["key", "x", "status", "message"]
PARAMETERS = {"command": "test", "grid": [3, 3]}


def fill(path, keys, status="ok"):
    with RunFolder(path, PARAMETERS, COLUMNS) as folder:
        for k in keys:
            folder.append({"key": k, "x": 0.1 * len(k), "status": status, "message": "a,b\nc"})
    return folder


def test_rows_are_flushed_as_they_are_appended(tmp_path):
    folder = RunFolder(tmp_path / "run", PARAMETERS, COLUMNS)
    with folder:
        folder.append({"key": "p/1", "x": 0.1, "status": "ok", "message": ""})
        assert read_points(folder.path)["p/1"]["x"] == "0.1"          # on disk before the end
        assert (folder.path / INDEX_FILE).read_text() == "p/1\n"
    assert read_points(folder.path)["p/1"]["x"] == repr(0.1)


def test_an_existing_folder_needs_resume_or_force(tmp_path):
    fill(tmp_path / "run", ["a"])
    with pytest.raises(InputError, match="--resume to continue its run or --force"):
        RunFolder(tmp_path / "run", PARAMETERS, COLUMNS)
    folder = RunFolder(tmp_path / "run", PARAMETERS, COLUMNS, force=True)
    assert folder.kept == 0 and read_points(folder.path) == {}


def test_force_does_not_delete_a_folder_that_is_not_a_run(tmp_path):
    other = tmp_path / "mine"
    other.mkdir()
    (other / "notes.txt").write_text("keep me")
    with pytest.raises(InputError, match="not"):
        RunFolder(other, PARAMETERS, COLUMNS, force=True)
    assert (other / "notes.txt").read_text() == "keep me"


def test_resume_keeps_complete_indexed_rows_only(tmp_path):
    path = tmp_path / "run"
    fill(path, ["a", "b", "c"])
    with open(path / POINTS_FILE, "a") as handle:            # killed while writing rows:
        handle.write("d,0.1,ok,\n")                           # a row whose index never came
        handle.write("e,0.")                                  # and a cut row
    with open(path / INDEX_FILE, "a") as handle:
        handle.write("f")                                     # a cut index line
    rows = []
    folder = RunFolder(path, PARAMETERS, COLUMNS, resume=True, on_row=rows.append)
    assert [r[0] for r in rows] == ["a", "b", "c"] and folder.kept == 3
    assert rows[0] == ["a", "0.1", "ok", "a,b c"]
    assert set(read_points(path)) == {"a", "b", "c"}
    assert (path / INDEX_FILE).read_text() == "a\nb\nc\n"


def test_resume_drops_engine_errors_to_compute_them_again(tmp_path):
    path = tmp_path / "run"
    fill(path, ["a", "b"], status="error")
    assert RunFolder(path, PARAMETERS, COLUMNS, resume=True).kept == 0
    assert read_points(path) == {} and (path / INDEX_FILE).read_text() == ""


def test_resume_drops_an_error_in_the_middle_and_keeps_what_follows(tmp_path):
    """The files are rewritten as they are read once a row is dropped: the rows after it stay,
    in order, each with its index line."""
    path = tmp_path / "run"
    with RunFolder(path, PARAMETERS, COLUMNS) as folder:
        for key, status in (("a", "ok"), ("b", "error"), ("c", "failed"), ("d", "ok")):
            folder.append({"key": key, "x": 1.5, "status": status, "message": ""})
    with open(path / POINTS_FILE, "a") as handle:
        handle.write("e,0.")                                  # and a cut row at the end
    rows = []
    RunFolder(path, PARAMETERS, COLUMNS, resume=True, on_row=rows.append)
    assert [r[0] for r in rows] == ["a", "c", "d"]
    assert list(read_points(path)) == ["a", "c", "d"]
    assert (path / INDEX_FILE).read_text() == "a\nc\nd\n"
    assert not list(path.glob("*.tmp"))
    with RunFolder(path, PARAMETERS, COLUMNS, resume=True) as folder:     # and appends after them
        folder.append({"key": "b", "x": 1.5, "status": "ok", "message": ""})
    assert list(read_points(path)) == ["a", "c", "d", "b"]


def test_resume_refuses_other_parameters(tmp_path):
    fill(tmp_path / "run", ["a"])
    with pytest.raises(InputError, match=r"grid: folder \[3, 3\], now \[4, 4\]"):
        RunFolder(tmp_path / "run", {**PARAMETERS, "grid": [4, 4]}, COLUMNS, resume=True)
    with pytest.raises(InputError, match="nothing to resume"):
        RunFolder(tmp_path / "empty", PARAMETERS, COLUMNS, resume=True)
