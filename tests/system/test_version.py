"""One version: every FMU's modelDescription states the package's (orchestrator.__version__,
which pyproject.toml reads too; the wheel's is checked in test_installed.py)."""

import pytest
from fmpy import read_model_description

from orchestrator import __version__
from orchestrator.builds.products import NATIVE3_VEHICLE, NATIVE_THRUST_LAW, THRUST_LAW, ensure


@pytest.fixture(scope="module")
def fmus(fmu_path, native_fmu_path):
    return [fmu_path, native_fmu_path, ensure(NATIVE3_VEHICLE).path, ensure(THRUST_LAW).path,
            ensure(NATIVE_THRUST_LAW).path]


def test_every_fmu_states_the_package_version(fmus):
    assert {path.name: read_model_description(str(path)).version for path in fmus} == {
        path.name: __version__ for path in fmus}
    assert len(fmus) == 5
