"""Fixtures of the host tests: each host present (a skip locally, a failure on CI) and the fmpy reference."""

import shutil

import pytest

from tests.conftest import in_ci
from tests.fmi import hosts


def _available(check, *args):
    """check(*args), turning HostUnavailable into a skip with the reason, or a failure on CI."""
    try:
        return check(*args)
    except hosts.HostUnavailable as error:
        if in_ci():
            pytest.fail(f"third-party host missing on CI: {error}")
        pytest.skip(str(error))


@pytest.fixture(scope="session")
def fmu(fmu_path, tmp_path_factory):
    """A private copy of build/RV6DOF.fmu: every host of the session flies the same bytes,
    even if the build is refreshed meanwhile."""
    copy = tmp_path_factory.mktemp("fmu") / fmu_path.name
    shutil.copyfile(fmu_path, copy)
    return copy


@pytest.fixture(scope="session")
def ecos_cli():
    """Path of the ecos command-line engine, runnable with the native-host environment."""
    _available(hosts.native_python_env)
    _available(hosts.require_program, "unzip", "unzip")
    return _available(hosts.ecos_executable)


@pytest.fixture(scope="session")
def ecos_api():
    _available(hosts.require_module, "ecospy")
    _available(hosts.require_program, "unzip", "unzip")


@pytest.fixture(scope="session")
def libcosim():
    _available(hosts.require_module, "libcosimpy")


@pytest.fixture(scope="session")
def fmutool(fmu):
    """fmutool's check command line for the FMU."""
    _available(hosts.require_module, "fmu_manipulation_toolbox")
    _available(hosts.fmutool_executable)
    return hosts.fmutool_command(fmu)


@pytest.fixture(scope="session")
def example(fmu):
    """(step size s, number of steps) of the FMU's default experiment: 0.01 s, 1550."""
    return hosts.example_steps(fmu)


def _fmpy(fmu, workdir, **extra):
    report = hosts.fly("fmpy", fmu, hosts.EXAMPLE, workdir, **extra)
    assert report["physics_files"] and all("/resources/rv6dof/" in f for f in report["physics_files"])
    return report


@pytest.fixture(scope="session")
def reference(fmu, tmp_path_factory):
    """fmpy's flight of the example (hosts.EXAMPLE) with steps of exactly h."""
    return _fmpy(fmu, tmp_path_factory.mktemp("fmpy"))


@pytest.fixture(scope="session")
def reference_ns(fmu, tmp_path_factory):
    """fmpy's flight of the example on libcosim's communication points (integer ns)."""
    return _fmpy(fmu, tmp_path_factory.mktemp("fmpy_ns"), time_grid="nanoseconds")
