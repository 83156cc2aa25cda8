"""build/RV6DOF_native.fmu in the third-party hosts with no Python help: no LD_PRELOAD of
libpython, no PYTHONPATH. The ecos engine, its Python API and libcosim must fly the
example like fmpy flies the same native FMU (within 1e-12 of each channel's largest
magnitude), and fmpy's native flight is the Python FMU's, bit for bit."""

import os
import shutil
import subprocess

import numpy as np
import pytest

from orchestrator.fmi.ssp import write_ssp
from tests.fmi import hosts
from tests.fmi.test_ssp import COMPONENTS

pytestmark = pytest.mark.hosts
TOLERANCE = 1e-12


def _without_python(workdir):
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "LD_PRELOAD")}
    env["TMPDIR"] = str(workdir)
    return env


@pytest.fixture(scope="module")
def native_fmu(tmp_path_factory):
    from orchestrator.builds.products import NATIVE_VEHICLE, ensure

    path = ensure(NATIVE_VEHICLE).path
    copy = tmp_path_factory.mktemp("native_fmu") / path.name
    shutil.copyfile(path, copy)
    return copy


@pytest.fixture(scope="module")
def native_reference(native_fmu, tmp_path_factory):
    return hosts.fly("fmpy", native_fmu, hosts.EXAMPLE, tmp_path_factory.mktemp("native_fmpy"))


@pytest.fixture(scope="module")
def native_reference_ns(native_fmu, tmp_path_factory):
    return hosts.fly("fmpy", native_fmu, hosts.EXAMPLE, tmp_path_factory.mktemp("native_fmpy_ns"),
                     time_grid="nanoseconds")


@pytest.fixture(scope="module")
def native_archive(native_fmu, tmp_path_factory):
    start, stop, step = hosts.default_experiment(native_fmu)
    path = tmp_path_factory.mktemp("native_ssp") / "example_native.ssp"
    return path, write_ssp(path, native_fmu, COMPONENTS, start_time=start, stop_time=stop, step_size=step)


def _assert_agrees(reference, result, steps):
    worst = hosts.compare(reference, result, steps, relative_to="channel")
    assert max(worst.values()) <= TOLERANCE, worst
    assert result["physics_files"] == []
    target, candidate = (np.array(result["outputs"][c][-1]) for c in ("target", "candidate"))
    assert hosts.relative_difference(target, candidate).max() > 0.1, "candidate flew like the target"


def test_fmpy_flies_the_native_fmu_like_the_python_fmu(native_reference, reference, example):
    assert native_reference["steps"] == reference["steps"] == list(range(example[1] + 1))
    assert native_reference["outputs"] == reference["outputs"]          # bit for bit


def test_ecos_cli_flies_the_native_archive_without_python(ecos_cli, native_archive, native_reference,
                                                          example, tmp_path):
    """ecos prints reals with "%f": its CSV must be fmpy's values, digit for digit."""
    path, name = native_archive
    step, steps = example
    command = hosts.ecos_simulate_command(ecos_cli, path, name, steps * step, step)
    done = subprocess.run(command, capture_output=True, text=True, timeout=900, env=_without_python(tmp_path),
                          cwd=str(tmp_path))
    assert done.returncode == 0 and "[warning]" not in done.stdout and "[error]" not in done.stdout, \
        done.stdout[-3000:] + done.stderr[-3000:]
    iterations, columns = hosts.read_ecos_csv(tmp_path / f"{path.stem}.csv")
    assert iterations[:steps + 1] == list(range(steps + 1))
    for component, rows in native_reference["outputs"].items():
        for index, state in enumerate(hosts.STATES):
            expected = ["%f" % row[index] for row in rows]
            assert columns[component][state][:steps + 1] == expected, (component, state)


def test_ecos_api_flies_the_native_fmu_like_fmpy(ecos_api, native_fmu, native_reference, example, tmp_path):
    result = hosts.fly("ecos-api", native_fmu, hosts.EXAMPLE, tmp_path)
    assert result["steps"] == list(range(example[1] + 1))
    _assert_agrees(native_reference, result, example[1])


def test_ecos_engine_flies_the_native_archive_like_fmpy(ecos_api, native_fmu, native_archive,
                                                        native_reference, example, tmp_path):
    path, name = native_archive
    result = hosts.fly("ecos-ssp", native_fmu, {n: {} for n in COMPONENTS}, tmp_path, ssp=str(path),
                       parameter_set=name)
    _assert_agrees(native_reference, result, example[1])


def test_libcosim_flies_the_native_fmu_like_fmpy(libcosim, native_fmu, native_reference_ns, example, tmp_path):
    result = hosts.fly("libcosim", native_fmu, hosts.EXAMPLE, tmp_path)
    assert result["steps"] == list(range(1, example[1] + 1))
    _assert_agrees(native_reference_ns, result, example[1])


def test_libcosim_flies_the_native_archive_like_fmpy(libcosim, native_fmu, native_archive,
                                                     native_reference_ns, example, tmp_path):
    path, _ = native_archive
    result = hosts.fly("libcosim-ssp", native_fmu, {n: {} for n in COMPONENTS}, tmp_path, ssp=str(path))
    _assert_agrees(native_reference_ns, result, example[1])
