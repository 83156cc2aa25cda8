"""One version: every FMU's modelDescription states the package's (orchestrator.__version__,
which pyproject.toml reads too; the wheel's is checked in test_installed.py)."""

import pytest
from fmpy import read_model_description

from orchestrator import __version__
from orchestrator.fmi.build import ensure_thrust_law_fmu
from orchestrator.fmi.native3_build import ensure_native3_fmu
from orchestrator.fmi.thrust_law_native import ensure_native_thrust_law_fmu


@pytest.fixture(scope="module")
def fmus(fmu_path, native_fmu_path):
    return [fmu_path, native_fmu_path, ensure_native3_fmu().path, ensure_thrust_law_fmu().path,
            ensure_native_thrust_law_fmu().path]


def test_every_fmu_states_the_package_version(fmus):
    assert {path.name: read_model_description(str(path)).version for path in fmus} == {
        path.name: __version__ for path in fmus}
    assert len(fmus) == 5
