"""--force and the staging sweep touch only what trajmatch wrote (issue: reliability round 4,
items 1-4). Each case runs the real `trajmatch` command on real folders holding a user's files
and checks every one of them is still there, byte for byte."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from orchestrator.io.output_folder import MARKER, OutputFolder
from orchestrator.io.replace_guard import MARKER_HEADER, remove_stale_staging

ROOT = Path(__file__).resolve().parents[2]
TRAJMATCH = Path(sys.executable).with_name("trajmatch")
MODELS = ROOT / "models"


def trajmatch(cwd: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([str(TRAJMATCH), *args], cwd=cwd, capture_output=True, text=True, timeout=300)


def snapshot(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def made_by_trajmatch(folder: Path, files: dict[str, Path]) -> Path:
    """A finished trajmatch output folder holding copies of `files` (name -> source) as its outputs."""
    with OutputFolder(folder) as out:
        for name, source in files.items():
            shutil.copyfile(source, out.file(name))
    return folder


def telemetry_scenario(tmp_path: Path, **paths: Path) -> Path:
    """telemetry.yaml with its reference file, vehicle, aero database or atmosphere at `paths`."""
    text = (MODELS / "scenarios" / "telemetry.yaml").read_text()
    reference = paths.get("reference", MODELS / "telemetry" / "synthetic_flight.csv")
    vehicle = paths.get("vehicle", MODELS / "vehicles" / "lightweight.yaml")
    if "aero" in paths:
        vehicle = tmp_path / "vehicle_with_aero.yaml"
        vehicle.write_text((MODELS / "vehicles" / "lightweight.yaml").read_text().replace(
            "  parameters:\n", f"  parameters:\n    aero_database: {paths['aero']}\n", 1))
    text = text.replace("../telemetry/synthetic_flight.csv", str(reference))
    text = text.replace("../vehicles/lightweight.yaml", str(vehicle))
    if "atmosphere" in paths:
        text = text.replace("  density_scale: 1.0\n", f"  density_scale: 1.0\n  atmosphere: {paths['atmosphere']}\n")
    scenario = tmp_path / "scenario.yaml"
    scenario.write_text(text)
    return scenario


@pytest.mark.parametrize("kind, name, source", [
    ("reference", "trajectories.csv", MODELS / "telemetry" / "synthetic_flight.csv"),
    ("vehicle", "vehicle.yaml", MODELS / "vehicles" / "lightweight.yaml"),
    ("aero", "aero.json", MODELS / "aero" / "example_sphere_cone.json"),
    ("atmosphere", "air.csv", MODELS / "atmosphere" / "us1976.csv"),
])
def test_force_never_replaces_a_run_folder_holding_a_file_the_scenario_reads(tmp_path, kind, name, source):
    """Item 1: an earlier run's folder holding this run's reference (or vehicle, aero, atmosphere)."""
    truth = made_by_trajmatch(tmp_path / "runs" / "truth", {name: source})
    scenario = telemetry_scenario(tmp_path, **{kind: truth / name})
    before = snapshot(truth)
    done = trajmatch(tmp_path, "optimize", str(scenario), "-o", str(truth), "--force")
    assert done.returncode == 2, done.stdout + done.stderr
    assert f"holds this run's input {truth / name}" in done.stderr and "Traceback" not in done.stderr
    assert snapshot(truth) == before


@pytest.mark.parametrize("command", ["surface", "robustness"])
def test_a_file_named_run_json_does_not_make_a_folder_replaceable(tmp_path, command):
    """Item 2: any folder with a run.json (a user's, another tool's) was replaced, subfolders included."""
    mine = tmp_path / "mine"
    (mine / "photos").mkdir(parents=True)
    (mine / "run.json").write_text('{"format": 1, "parameters": {}}')
    (mine / "photos" / "a.jpg").write_bytes(b"a user's photo")
    before = snapshot(mine)
    done = trajmatch(tmp_path, command, str(MODELS / "scenarios" / "example.yaml"), "-o", str(mine), "--force")
    assert done.returncode == 2, done.stdout + done.stderr
    assert f"no {MARKER} in it" in done.stderr and "Traceback" not in done.stderr
    assert snapshot(mine) == before


def test_a_marker_file_without_trajmatch_content_does_not_count(tmp_path):
    """Item 2: the marker is checked for its content, not only its name."""
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / MARKER).write_text("")
    (mine / "notes.txt").write_text("keep")
    done = trajmatch(tmp_path, "simulate", str(MODELS / "scenarios" / "example.yaml"), "-o", str(mine), "--force")
    assert done.returncode == 2 and f"no {MARKER} in it" in done.stderr, done.stderr
    assert (mine / "notes.txt").read_text() == "keep"


@pytest.mark.parametrize("extra", ["my_clone/.git/HEAD", "notes.txt", "subfolder/data.bin"])
def test_force_keeps_an_earlier_run_folder_the_user_put_something_in(tmp_path, fmu_path, extra):
    """Item 3: a repository (or any file) the user put inside an earlier output folder."""
    run = tmp_path / "runs" / "a"
    done = trajmatch(tmp_path, "simulate", str(MODELS / "scenarios" / "example.yaml"), "-o", str(run))
    assert done.returncode == 0, done.stderr
    (run / extra).parent.mkdir(parents=True, exist_ok=True)
    (run / extra).write_text("a user's file")
    before = snapshot(run)
    done = trajmatch(tmp_path, "simulate", str(MODELS / "scenarios" / "example.yaml"), "-o", str(run), "--force")
    assert done.returncode == 2, done.stdout + done.stderr
    assert "Traceback" not in done.stderr
    assert ("holds a repository (my_clone/.git)" if ".git" in extra else "which trajmatch did not write") in done.stderr
    assert snapshot(run) == before
    (run / extra).unlink()                        # once it is out, the folder is replaced
    if (run / extra).parent != run:
        shutil.rmtree(run / Path(extra).parts[0])
    done = trajmatch(tmp_path, "simulate", str(MODELS / "scenarios" / "example.yaml"), "-o", str(run), "--force")
    assert done.returncode == 0, done.stderr


def dead_pid() -> int:
    """The pid of a process that has ended."""
    child = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    return int(child.stdout)


def test_the_sweep_removes_only_staging_folders_trajmatch_made(tmp_path, fmu_path):
    """Item 4: every run swept P/.NAME.old-N and P/.NAME.partial-N of a dead pid, user files included."""
    parent = tmp_path / "home"
    parent.mkdir()
    (parent / ".bashrc.old-20240115").write_text("a user's old bashrc")
    (parent / ".photos.old-2019").mkdir()
    (parent / ".photos.old-2019" / "a.jpg").write_bytes(b"a photo")
    (parent / ".notes.partial-1").mkdir()
    (parent / ".notes.partial-1" / "n.txt").write_text("a user's draft")
    pid = dead_pid()
    stale = parent / f".run1.partial-{pid}"          # a killed run's staging folder
    stale.mkdir()
    (stale / MARKER).write_text(MARKER_HEADER + "\n")
    (stale / "trajectories.csv").write_text("cut sh")
    before = snapshot(parent)
    done = trajmatch(parent, "simulate", str(MODELS / "scenarios" / "example.yaml"), "-o", str(parent / "run1"))
    assert done.returncode == 0, done.stderr
    assert not stale.exists()
    kept = {k: v for k, v in before.items() if not k.startswith(stale.name)}
    assert {k: v for k, v in snapshot(parent).items() if not k.startswith("run1/")} == kept


def test_the_sweep_spares_a_live_run_and_files(tmp_path):
    live = tmp_path / f".run.partial-{os.getpid()}"
    live.mkdir()
    (live / MARKER).write_text(MARKER_HEADER + "\n")
    file = tmp_path / f".run.old-{dead_pid()}"
    file.write_text(MARKER_HEADER + "\n")
    assert remove_stale_staging(tmp_path) == []
    assert live.is_dir() and file.is_file()
