"""Fixtures of the native FMU tests: build/RV6DOF_native.fmu, rebuilt first if its sources changed."""

import zipfile
from pathlib import Path

import pytest


@pytest.fixture(scope="session")
def native_sources(native_fmu_path, tmp_path_factory) -> Path:
    """The sources/ folder packed in the native FMU, extracted."""
    folder = tmp_path_factory.mktemp("native_sources")
    with zipfile.ZipFile(native_fmu_path) as archive:
        for name in archive.namelist():
            if name.startswith("sources/"):
                (folder / Path(name).name).write_bytes(archive.read(name))
    return folder
