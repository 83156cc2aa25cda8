"""Input files and the values quoted from them stay bounded: a size limit before parsing, short quotes."""

import re
import subprocess
import sys
import time

import pytest

from orchestrator.cli import main
from orchestrator.config.reader import MAX_INPUT_BYTES
from orchestrator.config.scenario import load_scenario
from orchestrator.errors import SHOWN_CHARACTERS, InputError, shown

BOMB = "[&a [x, x, x, x, x, x, x, x, x, x], " + ", ".join(
    f"&{b} [{', '.join([f'*{a}'] * 10)}]" for a, b in zip("abcdefgh", "bcdefghi", strict=True)) + "]"
"""Nine levels of ten aliases: 10^9 leaves, a few hundred bytes of YAML."""


def test_shown_cuts_long_and_nested_values():
    assert shown(12.5) == "12.5"
    assert "..." in shown("x" * 1000) and len(shown("x" * 1000)) <= SHOWN_CHARACTERS
    nested = [[["y" * 50] * 50] * 50] * 50
    assert len(shown(nested)) <= SHOWN_CHARACTERS


def test_an_alias_bomb_as_a_value_gives_a_short_message_at_once(scenario_file, tmp_path):
    """10^9 leaves behind one key: quoted whole it would be gigabytes."""
    text = scenario_file.read_text().replace("scenario:\n", f"scenario:\n  description: {BOMB}\n"
                                             "  fmu: *i\n", 1)
    text = "\n".join(line for line in text.split("\n") if not line.startswith("  fmu: /"))
    path = tmp_path / "bomb.yaml"
    path.write_text(text)
    # Peak RSS of this process image (VmHWM): getrusage's ru_maxrss survives exec and
    # would report the forking test runner's own size.
    program = ("import re, sys\n"
               "from orchestrator.cli import main\n"
               "code = main(['similarity', sys.argv[1]])\n"
               "status = open('/proc/self/status').read()\n"
               "print(re.search(r'VmHWM:\\s+(\\d+) kB', status).group(1), file=sys.stderr)\n"
               "sys.exit(code)\n")
    started = time.monotonic()
    done = subprocess.run([sys.executable, "-c", program, str(path)], capture_output=True, text=True,
                          timeout=60)
    assert time.monotonic() - started < 20
    assert done.returncode == 2, done.stderr
    assert re.search(r"scenario.fmu: \[\[\[\[.{0,80} must be a string", done.stderr), done.stderr
    assert max(len(line) for line in done.stderr.splitlines()) < 400
    assert int(done.stderr.split()[-1]) < 400_000           # peak RSS, kB


def test_a_scenario_larger_than_the_limit_is_refused_before_parsing(tmp_path, capsys):
    path = tmp_path / "big.yaml"
    path.write_text("values: [" + "1, " * (MAX_INPUT_BYTES // 3 + 10) + "1]\n")
    started = time.monotonic()
    with pytest.raises(InputError, match="more than the limit of 1000000 bytes"):
        load_scenario(path)
    assert time.monotonic() - started < 2


def test_a_vehicle_file_larger_than_the_limit_is_refused(scenario_file, tmp_path):
    vehicle = tmp_path / "huge_vehicle.yaml"
    vehicle.write_text("#" * (MAX_INPUT_BYTES + 1))
    text = scenario_file.read_text()
    start = text.index("vehicle: ", text.index("candidate:"))
    path = tmp_path / "scenario.yaml"
    path.write_text(text[:start] + f"vehicle: {vehicle}" + text[text.index("\n", start):])
    with pytest.raises(InputError, match="huge_vehicle.yaml: is 1000001 bytes, more than the limit of 1000000 bytes"):
        load_scenario(path)


@pytest.mark.parametrize("command", [["similarity", "/dev/zero"], ["simulate", "/dev/zero", "-o", "X"]])
def test_an_endless_file_is_refused(command, tmp_path, capsys):
    command = [str(tmp_path / c) if c == "X" else c for c in command]
    started = time.monotonic()
    assert main(command) == 2
    assert "/dev/zero: is not a regular file (a FIFO, device or socket)" in capsys.readouterr().err
    assert time.monotonic() - started < 5


def test_a_result_file_larger_than_the_limit_is_refused(scenario_file, tmp_path, capsys):
    result = tmp_path / "result.json"
    result.write_text(" " * (MAX_INPUT_BYTES + 1))
    assert main(["simulate", str(scenario_file), "--result", str(result), "-o", str(tmp_path / "o")]) == 2
    assert "result.json: is 1000001 bytes, more than the limit of 1000000 bytes" in capsys.readouterr().err
