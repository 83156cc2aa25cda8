"""Progress on standard error and the -v/-q options (issue 30 item 7): a bar on a terminal,
plain lines without carriage returns in a file, nothing with -q, debug records with -v,
step messages on lines of their own; the API silent by default, a callback told increasing
counts. Real processes where the stream matters (a file, a pseudo-terminal)."""

import fcntl
import os
import re
import struct
import subprocess
import sys
import termios
from pathlib import Path

import pytest

from orchestrator.progress import Lines, ProgressEvent, Silent, Tracker
from tests.conftest import ROOT

TRAJMATCH = Path(sys.executable).with_name("trajmatch")
ITERATION_LINE = re.compile(r"^optimize: SLSQP \[similarity\], iteration (\d+)/4, J \S+, \d+ evaluations?, "
                            r"\d+\.\d s$")
STEP = "optimize: identifiability at the optimum (8 more flights)"
WALL_TIME = re.compile(r", \d+\.\d s$", re.M)


@pytest.fixture(scope="module")
def short(scenario_file, tmp_path_factory) -> Path:
    """The example with max_iterations 4: a few seconds, and the identifiability step after it."""
    path = tmp_path_factory.mktemp("progress") / "short.yaml"
    path.write_text(re.sub(r"max_iterations: \d+", "max_iterations: 4", scenario_file.read_text()))
    return path


def _run(tmp_path: Path, *argv, name: str = "run") -> tuple[str, str]:
    """`trajmatch ARGV` with stdout and stderr redirected to files: (stdout, stderr)."""
    out, err = tmp_path / f"{name}.stdout", tmp_path / f"{name}.stderr"
    with open(out, "w") as stdout, open(err, "w") as stderr:
        done = subprocess.run([str(TRAJMATCH), *map(str, argv)], stdout=stdout, stderr=stderr, timeout=120,
                              cwd=tmp_path)
    assert done.returncode == 0, err.read_text()[-3000:]
    return out.read_text(), err.read_bytes().decode()


def _on_a_terminal(tmp_path: Path, *argv) -> str:
    """`trajmatch ARGV` with stderr on a pseudo-terminal of 120 columns: what it drew there."""
    master, slave = os.openpty()
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 120, 0, 0))
    process = subprocess.Popen([str(TRAJMATCH), *map(str, argv)], stdout=subprocess.DEVNULL, stderr=slave,
                               cwd=tmp_path)
    os.close(slave)
    drawn = b""
    try:
        while chunk := os.read(master, 65536):
            drawn += chunk
    except OSError:                   # EIO: the process closed its end
        pass
    finally:
        os.close(master)
    assert process.wait(120) == 0, drawn.decode(errors="replace")[-3000:]
    return drawn.decode(errors="replace")


@pytest.fixture(scope="module")
def redirected(short, tmp_path_factory) -> tuple[str, str, Path]:
    """`trajmatch optimize SHORT -o OUT` with stdout and stderr in files: (stdout, stderr, OUT)."""
    folder = tmp_path_factory.mktemp("redirected")
    return (*_run(folder, "optimize", short, "-o", folder / "out"), folder / "out")


def test_optimize_to_a_file_writes_whole_lines(redirected):
    """stderr in a file: no carriage return; each iteration (4 of 4: a tenth of the work each
    and more) a sentence, the step on its own line after them."""
    _, stderr, _ = redirected
    assert "\r" not in stderr
    lines = stderr.splitlines()
    iterations = [int(m.group(1)) for m in map(ITERATION_LINE.match, lines) if m]
    assert iterations == [0, 1, 2, 3, 4], stderr
    assert lines.index(STEP) > max(i for i, line in enumerate(lines) if ITERATION_LINE.match(line)), stderr
    assert all(ITERATION_LINE.match(line) or line == STEP for line in lines), stderr


def test_quiet_shows_no_progress_and_the_same_stdout(redirected, short, tmp_path):
    stdout, _, out = redirected
    quiet_stdout, quiet_stderr = _run(tmp_path, "optimize", short, "-o", tmp_path / "b", "-q")
    assert quiet_stderr == ""
    assert WALL_TIME.sub("", quiet_stdout.replace(str(tmp_path / "b"), "OUT")) == \
        WALL_TIME.sub("", stdout.replace(str(out), "OUT"))


def test_optimize_on_a_terminal_draws_a_bar_and_the_step_above_it(short, tmp_path):
    drawn = _on_a_terminal(tmp_path, "optimize", short, "-o", tmp_path / "out")
    assert re.search(r"\roptimize SLSQP \[similarity\]: 100%\|█+\| 4/4 ", drawn), drawn
    assert f"\r{STEP}\r\n" in drawn or f"\r{STEP}\n" in drawn, drawn      # the bar cleared, a line of its own
    assert not re.search(r"\|[^\r\n]*identifiability", drawn), drawn          # never inside the bar


def test_a_fit_tells_its_iterations(native_fmu_path, tmp_path):
    """optimize on a scenario with experiments (the shipped telemetry fit): its solver's lines."""
    _, stderr = _run(tmp_path, "optimize", ROOT / "models" / "scenarios" / "telemetry.yaml", "-o", tmp_path / "fit")
    assert "\r" not in stderr
    lines = stderr.splitlines()
    assert lines[-1] == "optimize: the parameters' 95 % intervals", stderr    # after the last iteration's line
    assert lines and all(re.match(r"optimize: least_squares \[box centre\], iteration \d+/80, J \S+, "
                                  r"\d+ evaluations?, \d+\.\d s$", line) for line in lines[:-1]), stderr
    assert lines[0].startswith("optimize: least_squares [box centre], iteration 0/80, ")
    assert lines[-2].startswith("optimize: least_squares [box centre], iteration 12/80, ")


def test_verbose_adds_debug_records(short, tmp_path):
    _, stderr = _run(tmp_path, "optimize", short, "-o", tmp_path / "out", "-v")
    assert f"debug trajmatch.cli.app: trajmatch optimize {short} -o {tmp_path / 'out'} -v" in stderr
    debug = [line for line in stderr.splitlines() if line.startswith("debug trajmatch.progress: optimize: ")]
    assert len(debug) == 5, stderr                     # every iteration with its whole design
    assert all(re.search(r"iteration \d: J \S+, m=\S+, x_cm=\S+, Ixx=\S+, I=\S+, \d+ evaluations$", line)
               for line in debug), debug
    assert "\r" not in stderr and STEP in stderr.splitlines()


def test_surface_and_robustness_lines_count_points(scenario_file, tmp_path):
    _, stderr = _run(tmp_path, "surface", scenario_file, "-o", tmp_path / "s", "--grid", "4x5", "--serial",
                     "--cut-points", "0")
    lines = stderr.splitlines()
    assert "\r" not in stderr
    assert lines[0] == "surface Ixx x I: serial (this process): 20 of 20 points to compute"
    counts = [int(m.group(1)) for m in (re.match(r"surface Ixx x I: point (\d+)/20, 0 failed, 0 lost, best J \S+, "
                                                 r"(\S+ points/s, (\d+ s left, )?)?\d+\.\d s$", line)
                                        for line in lines[1:]) if m]
    assert re.search(r"point 20/20, .*, \S+ points/s, \d+\.\d s$", lines[-1]), lines[-1]   # a rate, no time left
    assert re.search(r", \S+ points/s, \d+ s left, ", stderr), stderr
    assert len(counts) == len(lines) - 1 and counts == [1, 3, 5, 7, 9, 11, 13, 15, 17, 19, 20], stderr
    _, stderr = _run(tmp_path, "robustness", scenario_file, "-o", tmp_path / "r", "--samples", "8", "--serial",
                     name="robustness")
    assert "\r" not in stderr
    assert stderr.splitlines()[0] == "robustness: serial (this process): 10 of 10 points to compute"
    assert stderr.splitlines()[-1].startswith("robustness: point 10/10, 0 failed, 0 lost, best J ")


def test_aero_generate_tells_each_load_table(tmp_path):
    """A coarse mesh and grid (a second): the ten load tables, one line each, then the file."""
    geometry = (ROOT / "models" / "aero" / "example_geometry.yaml").read_text()
    for key, value in (("alpha_step_deg", 30.0), ("log10_knudsen_step", 1.0), ("cap_rings", 4),
                       ("cone_rings", 8), ("base_rings", 4), ("azimuth_panels", 16)):
        geometry = re.sub(rf"^(\s+{key}:) \S+", rf"\1 {value}", geometry, count=1, flags=re.M)
    (tmp_path / "small.yaml").write_text(geometry)
    stdout, stderr = _run(tmp_path, "aero", "generate", "small.yaml", "-o", "small.json")
    assert stdout.startswith("wrote small.json (7 log10 Kn x 7 alpha, ")
    assert "\r" not in stderr
    tables = [f"{regime}, {name}" for regime in ("continuum", "free-molecular")
              for name in ("static", "pitch rate +", "pitch rate -", "roll rate +", "roll rate -")]
    assert WALL_TIME.sub("", stderr).splitlines() == [f"aero generate: load table {i}/10 ({table})"
                                                      for i, table in enumerate(tables, 1)]
    _, quiet = _run(tmp_path, "aero", "generate", "small.yaml", "-o", "small.json", "-q", name="quiet")
    assert quiet == ""


def test_every_command_takes_verbose_and_quiet():
    from orchestrator.cli import build_parser

    parser = build_parser()
    for command in (["build"], ["similarity", "s.yaml"], ["simulate", "s.yaml", "-o", "o"],
                    ["optimize", "s.yaml", "-o", "o"], ["optimise", "s.yaml", "-o", "o"],
                    ["export-ssp", "s.yaml", "-o", "o.ssp"], ["surface", "s.yaml", "-o", "o"],
                    ["robustness", "s.yaml", "-o", "o"], ["identify", "s.yaml"], ["aero", "generate", "g", "-o", "d"],
                    ["aero", "plot", "d", "-o", "p"], ["aero", "convert", "d", "-o", "t"]):
        assert parser.parse_args([*command, "-q"]).quiet and not parser.parse_args([*command, "-q"]).verbose
        assert parser.parse_args([*command, "--verbose"]).verbose
        assert parser.parse_args([*command, "--quiet"]).quiet          # the old spelling


def test_the_api_is_silent_by_default_and_tells_a_callback(scenario_file, tmp_path, capfd):
    import trajmatch

    trajmatch.surface(scenario_file, tmp_path / "silent", grid=(3, 2), cut_points=0)
    assert capfd.readouterr().err == ""
    events: list[ProgressEvent] = []
    result = trajmatch.surface(scenario_file, tmp_path / "told", grid=(3, 2), cut_points=0, progress=events.append)
    assert capfd.readouterr().err == ""
    assert events[0].step == "serial (this process): 6 of 6 points to compute"
    assert [e.done for e in events[1:]] == [1, 2, 3, 4, 5, 6] and {e.total for e in events} == {6}
    assert result.points == 6 and str(events[-1]).startswith("surface: point 6/6, 0 failed, 0 lost, best J ")


def test_the_api_optimise_tells_iterations_and_steps(short, tmp_path, capfd):
    import trajmatch

    events: list[ProgressEvent] = []
    result = trajmatch.optimise(short, tmp_path / "out", progress=events.append)
    counts = [e.done for e in events if not e.step]
    assert counts == sorted(counts) and counts[-1] == result.iterations == 4
    assert [e.detail.split(",")[0] for e in events if not e.step] == [f"iteration {i}/4" for i in range(5)]
    assert [e.step for e in events if e.step] == ["identifiability at the optimum (8 more flights)"]
    assert capfd.readouterr().err == ""
    trajmatch.optimise(short, tmp_path / "lines", progress=True)        # stderr is no terminal here
    stderr = capfd.readouterr().err
    assert "\r" not in stderr and STEP.replace("optimize", "optimise") in stderr.splitlines()
    with pytest.raises(trajmatch.InputError, match=r"optimise\(\): progress 'yes': must be True, False, None"):
        trajmatch.optimise(short, tmp_path / "bad", progress="yes")


def test_plain_lines_are_throttled_to_tenths_stages_and_the_last_state():
    written = []

    class Stream:
        def write(self, text):
            written.append(text)

        def flush(self):
            pass

    lines = Lines(Stream(), every_s=1e9)
    tracker = Tracker("task", 100, lines)
    for done in range(1, 96):
        tracker.update(done, stage="one" if done < 50 else "two")
    tracker.step("a step")
    tracker.close()
    shown = [int(re.match(r"task: \w+, (\d+)/100, ", text).group(1)) if "step" not in text else text
             for text in written]
    # 95: the state the step follows, written before it (it came after the last state shown)
    assert shown == [1, 11, 21, 31, 41, 50, 60, 70, 80, 90, 95, "task: a step\n"]
    assert all(text.endswith("\n") and "\r" not in text for text in written)
    written.clear()
    every = Tracker("task", 100, Lines(Stream(), every_s=0.0))      # the time rule alone: each count
    for done in (1, 2, 2, 3):
        every.update(done)
    assert [text.split(",")[0] for text in written] == ["task: 1/100", "task: 2/100", "task: 3/100"]
    Tracker("task", 3, Silent()).update()        # nothing to write, nothing raised
