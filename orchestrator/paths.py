"""Where the project's files are, and which FMU a scenario or `--fmu` names.

The FMUs of the vehicle are built from the same sources (`trajmatch build`, or on first
use into BUILD): `native` (build/RV6DOF_native.fmu, compiled C, FMI 2.0, the default),
`native3` (build/RV6DOF_native3.fmu, the same C model as FMI 3.0) and `python`
(build/RV6DOF.fmu, pythonfmu). A scenario's `scenario.fmu` or the `--fmu`
option names one of them or an FMU file.
"""

import os
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent
INSTALLED_FILES = PACKAGE / "_project"
"""A non-editable install's copy of models/ and fmu_src/ (setup.py puts it in the wheel)."""
INSTALLED = not (PACKAGE.parent / "fmu_src").is_dir() and (INSTALLED_FILES / "fmu_src").is_dir()
PROJECT_ROOT = INSTALLED_FILES if INSTALLED else PACKAGE.parent
"""Where models/ and fmu_src/ are: the repository (a checkout, an editable install) or the
installed package's copy."""
BUILD_DIR_VARIABLE = "TRAJMATCH_BUILD_DIR"


def _build_folder() -> Path:
    """Where the FMUs are built: $TRAJMATCH_BUILD_DIR if set; else the repository's build/, or,
    installed, the user's cache ($XDG_CACHE_HOME or ~/.cache)/trajmatch/build."""
    if os.environ.get(BUILD_DIR_VARIABLE):
        return Path(os.environ[BUILD_DIR_VARIABLE]).resolve()
    if not INSTALLED:
        return PROJECT_ROOT / "build"
    cache = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return cache / "trajmatch" / "build"


BUILD = _build_folder()
ATMOSPHERE_TABLE = PROJECT_ROOT / "models" / "atmosphere" / "us1976.csv"
DEFAULT_AERO_DATABASE = PROJECT_ROOT / "models" / "aero" / "example_sphere_cone.json"
PYTHON_FMU = BUILD / "RV6DOF.fmu"
NATIVE_FMU = BUILD / "RV6DOF_native.fmu"
NATIVE3_FMU = BUILD / "RV6DOF_native3.fmu"
THRUST_LAW_FMU = BUILD / "ThrustLaw.fmu"
THRUST_LAW_NATIVE_FMU = BUILD / "ThrustLaw_native.fmu"
FMU_KINDS = {"native": NATIVE_FMU, "python": PYTHON_FMU, "native3": NATIVE3_FMU}
COMPONENT_FMUS = {"thrust_law": THRUST_LAW_NATIVE_FMU, "thrust_law_python": THRUST_LAW_FMU}
"""FMUs a scenario component may name with `fmu:` besides a path (the project's builds): the
thrust law compiled from C (the default: no Python needed by any host) or its pythonfmu twin."""
DEFAULT_FMU_KIND = "native"


def fmu_path(text: str, base: Path) -> Path:
    """The FMU that `text` names: a kind in FMU_KINDS, or a path (relative to `base`)."""
    if text in FMU_KINDS:
        return FMU_KINDS[text]
    return _resolved(base / text) if not Path(text).is_absolute() else Path(text)


def _resolved(path: Path) -> Path:
    """`path` with its links resolved; absolute as it is when they loop (its reader says so)."""
    try:
        return path.resolve()
    except (RuntimeError, OSError):
        return Path(os.path.abspath(path))


def fmu_kind(path: Path) -> str:
    """native, python, or file (an FMU that is not one of the project's builds)."""
    resolved = _resolved(Path(path))
    return next((kind for kind, built in FMU_KINDS.items() if built.resolve() == resolved), "file")
