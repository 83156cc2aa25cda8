"""`trajmatch --help` and the parser load no numerical, plotting, FMI or cluster package:
the command answers at once; each command imports what it computes with."""

import json
import subprocess
import sys
from pathlib import Path

from tests.conftest import ROOT

HEAVY = ("numpy", "scipy", "matplotlib", "fmpy", "yaml", "dask", "distributed", "tqdm")


def test_the_parser_imports_nothing_heavy():
    program = ("import json, sys; from orchestrator.cli import build_parser; build_parser(); "
               f"print(json.dumps(sorted(m for m in {HEAVY!r} if m in sys.modules)))")
    done = subprocess.run([sys.executable, "-c", program], capture_output=True, text=True, timeout=120,
                          cwd=ROOT)
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout) == []


def test_help_answers():
    trajmatch = str(Path(sys.executable).with_name("trajmatch"))
    done = subprocess.run([trajmatch, "--help"], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0 and "optimize" in done.stdout and "surface" in done.stdout


SCIPY_PARTS = ("scipy.optimize", "scipy.linalg", "scipy.stats", "scipy.special", "scipy.interpolate")


def _scipy_loaded_by(command: list[str], out: Path) -> list[str]:
    """The SciPy subpackages loaded by the whole command (figures drawn inline, in-process)."""
    program = ("import json, sys, os; os.environ['TRAJMATCH_DRAW'] = 'inline'; "
               "from orchestrator.cli import main; sys.argv = ['trajmatch', *json.loads(sys.argv[1])]; "
               "code = main(); "
               f"print(json.dumps(sorted(m for m in {SCIPY_PARTS!r} if m in sys.modules))); sys.exit(code or 0)")
    done = subprocess.run([sys.executable, "-c", program, json.dumps([*command, "-o", str(out), "--force", "-q"])],
                          capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_simulate_loads_none_of_scipy_and_optimize_only_what_slsqp_needs(tmp_path):
    """SciPy where it is used, when it is used (issue 32): simulating flies and scores, so it
    needs none of it; the optimisation needs scipy.optimize (and what it imports), never
    scipy.stats or scipy.interpolate."""
    example = str(ROOT / "models" / "scenarios" / "example.yaml")
    assert _scipy_loaded_by(["simulate", example], tmp_path / "simulate") == []
    loaded = _scipy_loaded_by(["optimize", example], tmp_path / "optimize")
    assert "scipy.optimize" in loaded
    assert "scipy.stats" not in loaded and "scipy.interpolate" not in loaded
