"""Faults while a run writes or reads, in real processes (issue: reliability round 4,
items 5, 6, 10, 17, 30, 35): nothing computed is lost, nothing hangs, no traceback."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
TRAJMATCH = Path(sys.executable).with_name("trajmatch")
MODELS = ROOT / "models"
EXAMPLE = MODELS / "scenarios" / "example.yaml"
TELEMETRY = MODELS / "scenarios" / "telemetry.yaml"


def trajmatch(cwd: Path, *args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run([str(TRAJMATCH), *args], cwd=cwd, capture_output=True, text=True, timeout=timeout)


def telemetry_copy(tmp_path: Path, replace: dict[str, str], csv_text: str | None = None) -> Path:
    """telemetry.yaml with absolute paths, `replace` applied; its reference `csv_text` if given."""
    text = TELEMETRY.read_text().replace("../vehicles/", f"{MODELS}/vehicles/")
    reference = MODELS / "telemetry" / "synthetic_flight.csv"
    if csv_text is not None:
        reference = tmp_path / "reference.csv"
        reference.write_text(csv_text)
    text = text.replace("../telemetry/synthetic_flight.csv", str(reference))
    for old, new in replace.items():
        assert old in text, old
        text = text.replace(old, new)
    path = tmp_path / "scenario.yaml"
    path.write_text(text)
    return path


def test_a_fit_whose_bounds_cannot_be_computed_is_written_with_the_reason(tmp_path):
    """Item 5: a fit ending where the FMU refuses a neighbour of the Cramer-Rao differences
    (m at the FMU's lower limit) raised RuntimeError: a traceback, no result.json."""
    lines = (MODELS / "telemetry" / "synthetic_flight.csv").read_text().splitlines()
    header = next(i for i, line in enumerate(lines) if not line.startswith("#"))
    first, second = lines[header + 1].split(","), lines[header + 2].split(",")
    two_samples = "\n".join([lines[header], ",".join(["0.0", *first[1:]]), ",".join(["0.001", *second[1:]])]) + "\n"
    scenario = telemetry_copy(tmp_path, {
        "start: box_centre": "start: {m: 1.0e-6, x_cm: 0.0, Ixx: 0.65, I: 4.5, C_A_scale: 1.0}",
        "max_iterations: 80": "max_iterations: 1"}, two_samples)
    done = trajmatch(tmp_path, "optimize", str(scenario), "-o", str(tmp_path / "fit"))
    assert "Traceback" not in done.stderr, done.stderr
    result = json.loads((tmp_path / "fit" / "result.json").read_text())
    assert set(result["parameters"]) == {"m", "x_cm", "Ixx", "I", "C_A_scale"}
    reason = result["cramer_rao"]["unavailable"]
    assert reason.startswith("no Cramer-Rao bounds: experiment flight: the flight at m - 0.001")
    assert "must be >= 1e-06 kg" in reason
    assert f"warning: {reason}" in done.stdout


@pytest.mark.skipif(sys.platform != "linux", reason="ulimit -f and SIGXFSZ as on Linux")
def test_a_full_disk_keeps_result_json_names_the_file_and_leaves_no_cut_file(tmp_path):
    """Item 6: with a 1000-block file size limit the trajectories CSV cannot be written: the
    kept folder had a CSV cut mid-row and no result.json, and the message named no file."""
    done = subprocess.run(["bash", "-c", f'ulimit -f 1000; exec "{TRAJMATCH}" optimize "{EXAMPLE}" -o o'],
                          cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert done.returncode == 1, done.stderr
    assert "cannot write trajectories.csv: File too large; what was written is in" in done.stderr
    assert "Traceback" not in done.stderr
    kept, = tmp_path.glob("o.kept-*")
    assert not (tmp_path / "o").exists()
    result = json.loads((kept / "result.json").read_text())
    assert result["status"] in ("converged", "stopped") and result["J"] > 0
    names = sorted(p.name for p in kept.iterdir())
    assert "trajectories.csv" not in names and not [n for n in names if ".partial-" in n], names


def fifo(path: Path) -> Path:
    os.mkfifo(path)
    return path


@pytest.mark.parametrize("where", ["scenario", "result"])
def test_a_fifo_as_scenario_or_result_is_refused_at_once(tmp_path, where):
    """Item 10: a FIFO blocked in open() for ever."""
    pipe = fifo(tmp_path / "pipe")
    args = [str(pipe)] if where == "scenario" else [str(EXAMPLE), "--result", str(pipe)]
    started = time.monotonic()
    done = trajmatch(tmp_path, "simulate", *args, "-o", str(tmp_path / "o"), timeout=60)
    assert done.returncode == 2, done.stderr
    assert f"{pipe}: is not a regular file (a FIFO, device or socket)" in done.stderr
    assert time.monotonic() - started < 30 and "Traceback" not in done.stderr


@pytest.mark.parametrize("kind", ["directory", "fifo", "device"])
def test_a_reference_that_is_no_regular_file_is_named_as_such(tmp_path, kind):
    """Item 30: a directory, FIFO or device as reference.file was reported 'not found'."""
    path = {"directory": tmp_path, "fifo": tmp_path / "pipe", "device": Path("/dev/null")}[kind]
    if kind == "fifo":
        fifo(path)
    scenario = telemetry_copy(tmp_path, {})
    scenario.write_text(scenario.read_text().replace(str(MODELS / "telemetry" / "synthetic_flight.csv"), str(path)))
    done = trajmatch(tmp_path, "optimize", str(scenario), "-o", str(tmp_path / "o"), timeout=60)
    assert done.returncode == 2, done.stderr
    expected = "is a directory, not a regular file" if kind == "directory" else \
        "is not a regular file (a FIFO, device or socket)"
    assert f"experiments[0].reference.file: '{path}': {expected}" in done.stderr, done.stderr
    assert "not found" not in done.stderr


@pytest.mark.parametrize("where", ["vehicle", "reference", "scenario", "output"])
def test_a_symlink_loop_is_named_not_a_traceback(tmp_path, where):
    """Item 17: a relative path in a loop of symbolic links raised RuntimeError."""
    (tmp_path / "loop_a").symlink_to("loop_b")
    (tmp_path / "loop_b").symlink_to("loop_a")
    scenario = telemetry_copy(tmp_path, {})
    text = scenario.read_text()
    if where == "vehicle":
        text = text.replace(f"{MODELS}/vehicles/lightweight.yaml", "loop_a")
    if where == "reference":
        text = text.replace(str(MODELS / "telemetry" / "synthetic_flight.csv"), "loop_a")
    scenario.write_text(text)
    command = ["optimize", "loop_a" if where == "scenario" else "scenario.yaml", "-o",
               "loop_a" if where == "output" else "o"]
    done = trajmatch(tmp_path, *command, timeout=60)
    assert done.returncode == 2, done.stdout + done.stderr
    assert "is in a loop of symbolic links" in done.stderr and "Traceback" not in done.stderr


def test_a_second_run_into_a_surface_folder_being_written_is_refused(tmp_path):
    """Item 35: a `--resume` (or `--force`) while the first surface run writes its folder did the
    work twice. The first run is stopped (SIGSTOP) mid-run, holding its folder."""
    out = tmp_path / "s"
    first = subprocess.Popen([str(TRAJMATCH), "surface", str(EXAMPLE), "-o", str(out), "--grid", "60x60", "--serial",
                              "--quiet"], cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120
        while not ((out / "index.txt").is_file() and (out / "index.txt").read_text()):
            assert first.poll() is None and time.monotonic() < deadline, first.stderr.read() if first.stderr else ""
            time.sleep(0.05)
        first.send_signal(signal.SIGSTOP)
        for option in ("--resume", "--force"):
            done = trajmatch(tmp_path, "surface", str(EXAMPLE), "-o", str(out), "--grid", "60x60", "--serial",
                             option, timeout=60)
            assert done.returncode == 2, done.stderr
            assert "another trajmatch run is writing this folder" in done.stderr and "Traceback" not in done.stderr
        first.send_signal(signal.SIGKILL)
        first.wait(timeout=30)
    finally:
        if first.poll() is None:
            first.kill()
            first.wait()
    done = trajmatch(tmp_path, "surface", str(EXAMPLE), "-o", str(out), "--grid", "3x3", "--serial", "--force")
    assert done.returncode == 0, done.stderr           # the lock went with the process
