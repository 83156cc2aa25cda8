"""The stated limits (orchestrator.limits): a size past one is exit 2 naming the option
or key, at once, before any flight or progress bar.

Each case runs the real command in its own process, under a 2 GB address-space limit and a
timeout: without the limit checks these commands would run for minutes or hours and grow
without bound, so a missing check fails here by timeout or memory, not by a hung suite.
"""

import re
import resource
import subprocess
import sys
import time

import pytest

from orchestrator import limits

PROGRAM = "import sys\nfrom orchestrator.cli import main\nsys.exit(main(sys.argv[1:]))\n"
SECONDS = 30


def _two_gigabytes():
    resource.setrlimit(resource.RLIMIT_AS, (2 << 30, 2 << 30))


def _trajmatch(*argv: str) -> subprocess.CompletedProcess:
    started = time.monotonic()
    done = subprocess.run([sys.executable, "-c", PROGRAM, *argv], capture_output=True, text=True,
                          timeout=SECONDS, preexec_fn=_two_gigabytes)
    done.seconds = time.monotonic() - started      # type: ignore[attr-defined]
    return done


def _no_progress_bar(stderr: str) -> bool:
    return "%|" not in stderr and "it/s" not in stderr and "pt/s" not in stderr


def _with(scenario_file, tmp_path, pattern: str, replacement: str):
    text, count = re.subn(pattern, replacement, scenario_file.read_text(), flags=re.M)
    assert count, pattern
    path = tmp_path / "limits.yaml"
    path.write_text(text)
    return path


@pytest.mark.parametrize("command, fragment", [
    (["surface", "S", "-o", "OUT", "--grid", "100000x100000", "--serial"],
     "--grid 100000x100000: 10,000,000,000 points, more than the limit of 10,000,000"),
    (["surface", "S", "-o", "OUT", "--cut-points", "1000000000", "--serial"],
     "--cut-points 1000000000: must be <= 10,000"),
    (["optimize", "S", "-o", "OUT", "--robust", "1000000000"], "--robust 1000000000: must be <= 100,000"),
    (["optimize", "S", "-o", "OUT", "--robust", "8", "--robust-check", "1000000000"],
     "--robust-check 1000000000: must be <= 100,000"),
    (["optimize", "S", "-o", "OUT", "--robust", "8", "--robust-k", "nan"], "--robust-k nan: must be a finite number"),
    (["optimize", "S", "-o", "OUT", "--robust", "8", "--robust-k", "inf"], "--robust-k inf: must be a finite number"),
    (["optimize", "S", "-o", "OUT", "--robust", "8", "--robust-k", "1e6"],
     "--robust-k 1000000.0: must be between 0 and 10"),
    (["optimize", "S", "-o", "OUT", "--workers", "1000000"], "--workers 1000000: must be <= "),
    (["optimize", "S", "-o", "OUT", "--multistart", "100000000"], "--multistart 100000000: must be <= 1,000"),
    (["optimize", "S", "-o", "OUT", "--seed", "-1"], "--seed -1: must be >= 0"),
    (["robustness", "S", "-o", "OUT", "--samples", "1000000000", "--serial"],
     "--samples 1000000000: must be <= 10,000,000"),
    (["robustness", "S", "-o", "OUT", "--workers", "1000000"], "--workers 1000000: must be <= "),
])
def test_an_option_past_its_limit_is_refused_at_once(scenario_file, tmp_path, command, fragment):
    out = tmp_path / "out"
    argv = [str(scenario_file) if c == "S" else str(out) if c == "OUT" else c for c in command]
    done = _trajmatch(*argv)
    assert done.returncode == 2, done.stderr[-2000:]
    assert f"command line: {fragment}" in done.stderr
    assert _no_progress_bar(done.stderr) and "Traceback" not in done.stderr
    assert done.seconds < 15
    assert not out.exists()


@pytest.mark.parametrize("pattern, replacement, fragment", [
    (r"^  step_s: .*$", "  step_s: 1.0e-9", "experiment.step_s: 1e-09 must be >= 1e-06 s"),
    (r"^  step_s: .*$", "  step_s: 1.0e-4",
     "experiment.step_s: 0.0001: experiment.max_time_s / step_s = 600,000 communication steps, "
     "more than the limit of 200,000"),
    (r"^  max_iterations: .*$", "  max_iterations: 1000000000",
     "optimization.max_iterations: 1000000000 must be <= 10,000"),
    (r"^  samples: .*$", "  samples: 1000000000", "robustness.samples: 1000000000 must be <= 10,000,000"),
    (r"^  seed: .*$", "  seed: 100000000000000000000",
     "robustness.seed: 100000000000000000000 must be <= 4,294,967,295"),
    (r"^  workers: .*$", "  workers: 1000000", "optimization.workers 1000000: must be <= "),
])
def test_a_scenario_key_past_its_limit_is_refused_at_once(scenario_file, tmp_path, pattern, replacement,
                                                          fragment):
    path = _with(scenario_file, tmp_path, pattern, replacement)
    out = tmp_path / "out"
    done = _trajmatch("optimize", str(path), "-o", str(out))
    assert done.returncode == 2, done.stderr[-2000:]
    assert f"limits.yaml: {fragment}" in done.stderr
    assert _no_progress_bar(done.stderr) and done.seconds < 15
    assert not out.exists()


@pytest.mark.parametrize("pattern, replacement, fragment", [
    (r"^  azimuth_panels: .*$", "  azimuth_panels: 100000",
     "mesh: (cap_rings + cone_rings + base_rings) x azimuth_panels = 24,000,000 panels, "
     "more than the limit of 250,000"),
    (r"^  alpha_step_deg: .*$", "  alpha_step_deg: 0.001",
     "table.alpha_step_deg: 0.001: 30,720 panels x 180,001 angles, more than the limit of 50,000,000"),
    (r"^  log10_knudsen_step: .*$", "  log10_knudsen_step: 0.00001",
     "table: 108,600,181 alpha_total x log10 Kn cells, more than the limit of 250,000"),
])
def test_an_aero_mesh_or_table_past_its_limit_is_refused_at_once(tmp_path, pattern, replacement, fragment):
    from orchestrator.paths import PROJECT_ROOT

    geometry = (PROJECT_ROOT / "models" / "aero" / "example_geometry.yaml").read_text()
    text, count = re.subn(pattern, replacement, geometry, flags=re.M)
    assert count, pattern
    path = tmp_path / "big_geometry.yaml"
    path.write_text(text)
    out = tmp_path / "db.json"
    done = _trajmatch("aero", "generate", str(path), "-o", str(out))
    assert done.returncode == 2, done.stderr[-2000:]
    assert fragment in done.stderr and done.seconds < 15
    assert not out.exists()


def test_robustness_blames_the_seed_before_a_progress_bar(scenario_file, tmp_path):
    """Issue 17, item 15: --samples 4 --seed -1 named --samples, after drawing the bar."""
    out = tmp_path / "out"
    done = _trajmatch("robustness", str(scenario_file), "-o", str(out), "--samples", "4", "--seed", "-1",
                      "--serial")
    assert done.returncode == 2, done.stderr[-2000:]
    assert "command line: --seed -1: must be >= 0" in done.stderr
    assert "--samples" not in done.stderr
    assert _no_progress_bar(done.stderr)
    assert not out.exists()


def test_the_limits_are_stated_in_the_cli_reference():
    from orchestrator.paths import PROJECT_ROOT

    reference = (PROJECT_ROOT / "docs" / "cli.md").read_text()
    section = reference[reference.index("## Limits"):]
    for value in (f"{limits.MIN_STEP_S:g}", f"{limits.MAX_COMMUNICATION_STEPS:,}", f"{limits.MAX_GRID_POINTS:,}",
                  f"{limits.MAX_CUT_POINTS:,}", f"{limits.MAX_SAMPLES:,}", f"{limits.MAX_MULTISTART:,}",
                  f"{limits.MAX_ITERATIONS:,}", f"{limits.MAX_OUTPUT_ERROR_PASSES}", f"{limits.MAX_ROBUST_K:g}",
                  f"{limits.MAX_SEED:,}", f"{limits.WORKERS_PER_CORE} x", f"{limits.MAX_AERO_PANELS:,}",
                  f"{limits.MAX_AERO_PANEL_ANGLES:,}", f"{limits.MAX_AERO_TABLE_CELLS:,}"):
        assert value in section, value
