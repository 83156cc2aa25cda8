"""optimization.constraints has a stated limit (issue "reliability round 4", item 11): 60,000
aliased copies of one constraint (a 420 KB file) made `optimize` run past 60 s."""

import re
import subprocess
import sys
import time

import pytest

from orchestrator.config.scenario import load_scenario
from orchestrator.limits import MAX_CONSTRAINTS

PROGRAM = "import sys\nfrom orchestrator.cli import main\nsys.exit(main(sys.argv[1:]))\n"


def _with_constraints(scenario_file, tmp_path, count: int):
    """The example with `count` copies of its I_upper constraint, one anchor and aliases."""
    text = scenario_file.read_text()
    block = re.search(r"^  constraints:.*\n(    .*\n)+", text, flags=re.M)
    assert block, "the example's constraints"
    many = ("  constraints:\n    - &c {name: I_upper, linear: {I: 1.0, m: -0.015625}, upper: 6.0}\n"
            + "    - *c\n" * (count - 1))
    path = tmp_path / "constraints.yaml"
    path.write_text(text.replace(block.group(0), many))
    return path


@pytest.mark.parametrize("count", [MAX_CONSTRAINTS + 1, 60_000])
def test_too_many_constraints_are_refused_at_load(scenario_file, tmp_path, count):
    path = _with_constraints(scenario_file, tmp_path, count)
    out = tmp_path / "out"
    started = time.monotonic()
    done = subprocess.run([sys.executable, "-c", PROGRAM, "optimize", str(path), "-o", str(out), "--quiet"],
                          capture_output=True, text=True, timeout=30)
    assert time.monotonic() - started < 15
    assert done.returncode == 2, done.stderr[-2000:]
    assert (f"constraints.yaml: optimization.constraints: {count:,} constraints, more than the limit of "
            f"{MAX_CONSTRAINTS:,}") in done.stderr
    assert len(done.stderr.splitlines()) <= 3 and "Traceback" not in done.stderr
    assert not out.exists()


def test_constraints_up_to_the_limit_load(scenario_file, tmp_path):
    scenario = load_scenario(_with_constraints(scenario_file, tmp_path, MAX_CONSTRAINTS))
    assert len(scenario.optimization.constraints) == MAX_CONSTRAINTS
