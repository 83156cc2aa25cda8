"""build/RV6DOF.fmu in two independent native masters (ecos, libcosim) against fmpy.

The example (hosts.EXAMPLE): target = the FMU's defaults (full-weight vehicle
at the example start state), candidate = a lightweight parameter set, flown over
the FMU's default experiment (1550 steps of 0.01 s). Given the same doStep
calls, every host runs the same slave code on the same inputs, so the
acceptance bound is a relative difference below 1e-9 on every state channel at
every common time point. The ecos command-line engine sets parameters only
from an SSP: see test_ssp.py.
"""

import re
import subprocess
import zipfile

import pytest

from tests.fmi import hosts

pytestmark = pytest.mark.hosts


def test_ecos_python_api_flies_like_fmpy(ecos_api, fmu, reference, example, tmp_path):
    result = hosts.fly("ecos-api", fmu, hosts.EXAMPLE, tmp_path)
    assert result["steps"] == list(range(example[1] + 1))
    hosts.assert_flies_like(reference, result, example[1])


@pytest.fixture(scope="module")
def libcosim_flight(libcosim, fmu, tmp_path_factory):
    return hosts.fly("libcosim", fmu, hosts.EXAMPLE, tmp_path_factory.mktemp("libcosim"))


def test_libcosim_flies_like_fmpy_on_its_nanosecond_grid(libcosim_flight, reference_ns, example):
    """libcosim's times are integer ns, so its step sizes differ from 0.01 in the last bits;
    fmpy making the same calls gives the same states."""
    assert libcosim_flight["steps"] == list(range(1, example[1] + 1))   # initialised in step 1
    hosts.assert_flies_like(reference_ns, libcosim_flight, example[1])


def test_libcosim_nanosecond_grid_barely_moves_the_trajectory(libcosim_flight, reference, example):
    """Against steps of exactly 0.01 s the point-wise measure is ill-conditioned where a
    channel crosses zero (Y ~ 1e-15 m); relative to each channel's range the flights agree."""
    hosts.assert_flies_like(reference, libcosim_flight, example[1], relative_to="channel")


def _fmutool_lines(done):
    """(level, message) of each line of fmutool's log ("LEVEL    | message", on stdout)."""
    lines = []
    for line in (done.stdout + done.stderr).splitlines():
        level, bar, message = line.partition("|")
        if bar:
            lines.append((re.sub(r"\x1b\[[0-9;]*m", "", level).strip(), message.strip()))
    return lines


def test_fmutool_check_reports_no_problems(fmutool):
    done = subprocess.run(fmutool, capture_output=True, text=True, timeout=300)
    lines = _fmutool_lines(done)
    problems = [line for line in lines if line[0] not in ("INFO", "DEBUG")]
    assert done.returncode == 0 and not problems, (done.returncode, problems, done.stdout)
    messages = [message for _, message in lines]
    assert "This FMU seems to be compliant with FMI-2.0." in messages
    assert "No semantic error against the FMI-2 standard." in messages


def test_fmutool_check_fails_a_broken_copy(fmutool, fmu, tmp_path):
    """Control: the same check on a copy with one illegal attribute reports it and fails."""
    broken = tmp_path / "broken.fmu"
    with zipfile.ZipFile(fmu) as source, zipfile.ZipFile(broken, "w") as target:
        for item in source.infolist():
            data = source.read(item.filename)
            if item.filename == "modelDescription.xml":     # first output: X, calculated, given a start
                data = data.replace(b'initial="calculated">\n      <Real unit=',
                                    b'initial="calculated">\n      <Real start="0" unit=', 1)
                assert b'<Real start="0" unit="m"' in data
            target.writestr(item, data)
    command = [str(broken) if part == str(fmu) else part for part in fmutool]
    done = subprocess.run(command, capture_output=True, text=True, timeout=300)
    errors = [message for level, message in _fmutool_lines(done) if level == "ERROR"]
    assert done.returncode != 0
    assert any("a start value is not allowed (initial=calculated)" in e for e in errors), errors
