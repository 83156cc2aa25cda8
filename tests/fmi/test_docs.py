"""Every recipe in docs/interop.md, run as written, and its results checked against fmpy.

The code blocks run in order in one scratch directory laid out like the project
root (build/RV6DOF.fmu, .venv), so the SSP recipe feeds the ecos one. Python
blocks run in a fresh interpreter and print "NAME [11 final states]"; those
must match the fmpy reference's final states within 1e-9 (relative).
"""

import ast
import os
import re
import shlex
import shutil
import subprocess
import sys

import pytest

from tests.fmi import hosts

pytestmark = pytest.mark.hosts
DOC = hosts.ROOT / "docs" / "interop.md"
_BLOCK = re.compile(r"^```(python|sh)\n(.*?)^```$", re.S | re.M)


def _blocks():
    return _BLOCK.findall(DOC.read_text())


def test_doc_command_lines_are_the_tests():
    """The ecos and fmutool command lines in the doc are those tests/fmi/ run."""
    text = DOC.read_text()
    ecos = hosts.ecos_simulate_command("$ECOS", "build/example.ssp", "trajmatch", 15.5, 0.01)
    assert f'"$ECOS" {shlex.join(ecos[1:])}' in text
    fmutool = hosts.fmutool_command(hosts.ROOT / "build" / "RV6DOF.fmu")
    assert shlex.join([".venv/bin/fmutool", "-input", "build/RV6DOF.fmu", *fmutool[3:]]) in text


def test_doc_recipes_run_and_fly_like_fmpy(ecos_cli, ecos_api, libcosim, fmutool, fmu, reference,
                                           example, tmp_path):
    (tmp_path / "build").mkdir()
    shutil.copyfile(fmu, tmp_path / "build" / "RV6DOF.fmu")
    (tmp_path / ".venv").symlink_to(sys.prefix)
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "LD_PRELOAD")}
    env["TMPDIR"] = str(tmp_path)
    final = {name: rows[-1] for name, rows in reference["outputs"].items()}
    blocks = _blocks()
    assert [kind for kind, _ in blocks] == ["python", "python", "sh", "python", "python", "sh"]
    for kind, code in blocks:
        command = [sys.executable, "-c", code] if kind == "python" else ["bash", "-euo", "pipefail", "-c", code]
        done = subprocess.run(command, capture_output=True, text=True, timeout=900, env=env,
                              cwd=str(tmp_path))
        assert done.returncode == 0, f"{code}\n--- stdout:\n{done.stdout}\n--- stderr:\n{done.stderr}"
        printed = dict(line.split(" ", 1) for line in done.stdout.splitlines()
                       if line.startswith(("target [", "candidate [")))
        for name, values in printed.items():
            worst = hosts.relative_difference(final[name], ast.literal_eval(values)).max()
            assert worst < hosts.REL_TOL, f"{code}\n{name}: relative difference {worst}"
        if kind == "python" and "write_ssp" not in code:
            assert set(printed) == {"target", "candidate"}, done.stdout
    # The ecos recipe's CSV: the last row, printed with 6 decimals like fmpy's.
    iterations, columns = hosts.read_ecos_csv(tmp_path / "example.csv")
    assert iterations[-1] == example[1]
    for name, values in final.items():
        assert [columns[name][s][-1] for s in hosts.STATES] == ["%f" % v for v in values]
