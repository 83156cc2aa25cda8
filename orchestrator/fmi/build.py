"""Build build/RV6DOF.fmu and build/ThrustLaw.fmu from fmu_src/ with pythonfmu, add units and structure.

The vehicle FMU packs the slave script, the `rv6dof` physics package, the US
1976 atmosphere table and the default aero database under resources/; the
thrust-law FMU packs fmu_src/ThrustLaw.py and the same package (its law is
rv6dof.thrust_law). A content hash of an FMU's inputs is stored in its
resources/build_info.json; it is rebuilt only when that changes.
"""

import hashlib
import io
import json
import tempfile
import zipfile
from dataclasses import dataclass
from pathlib import Path
from xml.etree import ElementTree

from .. import __version__
from ..io.atomic import write_atomic
from ..paths import ATMOSPHERE_TABLE, DEFAULT_AERO_DATABASE, PACKAGE, PROJECT_ROOT, PYTHON_FMU, THRUST_LAW_FMU
from .model_structure import fmi2_model_structure

SLAVE_SCRIPT = PROJECT_ROOT / "fmu_src" / "RV6DOF.py"
PHYSICS_PACKAGE = PROJECT_ROOT / "fmu_src" / "rv6dof"
DEFAULT_FMU = PYTHON_FMU
THRUST_LAW_SCRIPT = PROJECT_ROOT / "fmu_src" / "ThrustLaw.py"
DEFAULT_THRUST_LAW_FMU = THRUST_LAW_FMU
BUILD_INFO = "resources/build_info.json"
VERSION_FILE = PACKAGE / "__init__.py"
"""Where the version every FMU's modelDescription states (__version__) is written: a build input."""

# FMI 2.0 base-unit exponents of every unit the FMU uses.
BASE_UNITS = {
    "m": {"m": 1}, "kg": {"kg": 1}, "s": {"s": 1}, "rad": {"rad": 1}, "1": {},
    "kg.m2": {"kg": 1, "m": 2}, "m/s": {"m": 1, "s": -1}, "m/s2": {"m": 1, "s": -2},
    "rad/s": {"rad": 1, "s": -1}, "N": {"kg": 1, "m": 1, "s": -2},
    "Pa": {"kg": 1, "m": -1, "s": -2}, "m3/s2": {"m": 3, "s": -2},
}


class BuildError(RuntimeError):
    """The FMU could not be built or failed validation."""


@dataclass(frozen=True)
class BuildResult:
    path: Path
    source_hash: str
    rebuilt: bool


MODEL_STRUCTURE = Path(__file__).resolve().with_name("model_structure.py")


def _inputs(aero_database: Path) -> list[Path]:
    files = [SLAVE_SCRIPT, Path(__file__).resolve(), MODEL_STRUCTURE, VERSION_FILE, ATMOSPHERE_TABLE, aero_database]
    files += sorted(p for p in PHYSICS_PACKAGE.rglob("*.py"))
    return files


def _hash_name(path: Path) -> str:
    """A hashed input's name: its path in the project (or its file name outside it)."""
    return str(path.relative_to(PROJECT_ROOT) if path.is_relative_to(PROJECT_ROOT) else path.name)


def source_hash(aero_database: Path = DEFAULT_AERO_DATABASE) -> str:
    """sha256 over the FMU's inputs (names and contents) and the pythonfmu version."""
    import pythonfmu

    digest = hashlib.sha256(f"pythonfmu {pythonfmu.__version__}\n".encode())
    for path in _inputs(aero_database):
        digest.update(_hash_name(path).encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


def stored_hash(fmu: Path) -> str | None:
    """The source hash recorded in an FMU, or None if it has none or is unreadable."""
    try:
        with zipfile.ZipFile(fmu) as archive:
            return json.loads(archive.read(BUILD_INFO))["source_hash"]
    except (OSError, KeyError, ValueError, zipfile.BadZipFile):
        return None


def fmu_sha256(fmu: Path) -> str:
    return hashlib.sha256(Path(fmu).read_bytes()).hexdigest()


def ensure_fmu(dest: Path = DEFAULT_FMU, aero_database: Path = DEFAULT_AERO_DATABASE,
               force: bool = False) -> BuildResult:
    """Build `dest` unless it is already up to date with its sources."""
    dest = Path(dest)
    for path in (SLAVE_SCRIPT, ATMOSPHERE_TABLE, aero_database):
        if not path.is_file():
            raise BuildError(f"missing FMU input {path}")
    wanted = source_hash(aero_database)
    if not force and dest.is_file() and stored_hash(dest) == wanted:
        return BuildResult(dest, wanted, rebuilt=False)
    with tempfile.TemporaryDirectory(prefix="trajmatch_build_") as work:
        raw = _pythonfmu_build(Path(work), aero_database)
        finished = Path(work) / "RV6DOF.fmu"
        _finish(raw, finished, wanted, aero_database)
        _install(finished, dest)
    return BuildResult(dest, wanted, rebuilt=True)


def _pythonfmu_build(work: Path, aero_database: Path) -> Path:
    from pythonfmu.builder import FmuBuilder

    staged_db = work / "staging" / "example_sphere_cone.json"
    staged_db.parent.mkdir()
    staged_db.write_bytes(Path(aero_database).read_bytes())
    return FmuBuilder.build_FMU(
        SLAVE_SCRIPT, dest=work / "raw",
        project_files=[PHYSICS_PACKAGE, ATMOSPHERE_TABLE, staged_db],
        needsExecutionTool=False,
    )


def _finish(raw: Path, out: Path, wanted: str, aero_database: Path | None, variables=None) -> None:
    """Copy the raw FMU, adding units, the ModelStructure and the package's version to
    modelDescription.xml (`variables`: the slave's table, default the vehicle's
    rv6dof.interface.VARIABLES) and the build info."""
    if variables is None:
        from rv6dof.interface import VARIABLES

        variables = VARIABLES
    info: dict = {"source_hash": wanted}
    if aero_database is not None:
        info["aero_database"] = Path(aero_database).name
    with zipfile.ZipFile(raw) as source, zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as target:
        for item in source.infolist():
            data = source.read(item.filename)
            if item.filename == "modelDescription.xml":
                units = {v.name: v.unit for v in variables if v.kind == "Real"}
                data = with_model_structure(add_units(data, units, __version__), variables)
            target.writestr(item, data)
        target.writestr(BUILD_INFO, json.dumps(info, indent=2))


def thrust_law_source_hash() -> str:
    """sha256 over the thrust-law FMU's inputs and the pythonfmu version."""
    import pythonfmu

    digest = hashlib.sha256(f"pythonfmu {pythonfmu.__version__}\nThrustLaw\n".encode())
    for path in [THRUST_LAW_SCRIPT, Path(__file__).resolve(), MODEL_STRUCTURE, VERSION_FILE,
                 *sorted(PHYSICS_PACKAGE.rglob("*.py"))]:
        digest.update(_hash_name(path).encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


def ensure_thrust_law_fmu(dest: Path = DEFAULT_THRUST_LAW_FMU, force: bool = False) -> BuildResult:
    """Build the thrust-law FMU `dest` (name ThrustLaw.fmu) unless it is up to date."""
    from pythonfmu.builder import FmuBuilder

    from rv6dof.thrust_law import VARIABLES

    dest = Path(dest)
    if not THRUST_LAW_SCRIPT.is_file():
        raise BuildError(f"missing FMU input {THRUST_LAW_SCRIPT}")
    wanted = thrust_law_source_hash()
    if not force and dest.is_file() and stored_hash(dest) == wanted:
        return BuildResult(dest, wanted, rebuilt=False)
    with tempfile.TemporaryDirectory(prefix="trajmatch_build_") as work:
        raw = FmuBuilder.build_FMU(THRUST_LAW_SCRIPT, dest=Path(work) / "raw",
                                   project_files=[PHYSICS_PACKAGE], needsExecutionTool=False)
        finished = Path(work) / "ThrustLaw.fmu"
        _finish(raw, finished, wanted, None, VARIABLES)
        _install(finished, dest)
    return BuildResult(dest, wanted, rebuilt=True)


def _install(finished: Path, dest: Path) -> None:
    """Validate a finished FMU with fmpy and write it to dest atomically; BuildError if invalid."""
    problems = validate(finished)
    if problems:
        raise BuildError("fmpy validate: " + "; ".join(problems))
    dest.parent.mkdir(parents=True, exist_ok=True)
    write_atomic(dest, finished.read_bytes())


def add_units(model_description: bytes, units: dict | None = None, version: str | None = None) -> bytes:
    """Declare UnitDefinitions and set the unit of every Real variable (units: name -> unit;
    default the vehicle's, rv6dof.interface.UNITS); set the model's version when given."""
    if units is None:
        from rv6dof.interface import UNITS

        units = UNITS

    root = ElementTree.parse(io.BytesIO(model_description)).getroot()
    if version is not None:
        root.set("version", version)
    definitions = ElementTree.Element("UnitDefinitions")
    for name in sorted(set(units.values())):
        unit = ElementTree.SubElement(definitions, "Unit", name=name)
        if BASE_UNITS[name]:
            ElementTree.SubElement(unit, "BaseUnit", {k: str(v) for k, v in BASE_UNITS[name].items()})
    position = [child.tag for child in root].index("CoSimulation") + 1
    root.insert(position, definitions)
    for variable in root.iter("ScalarVariable"):
        real = variable.find("Real")
        if real is not None:
            real.set("unit", units[variable.get("name", "")])
    ElementTree.indent(root)
    return ElementTree.tostring(root, encoding="UTF-8", xml_declaration=True)


def with_model_structure(model_description: bytes, variables) -> bytes:
    """pythonfmu's modelDescription.xml with the ModelStructure of `variables`, the slave's table
    (orchestrator.fmi.model_structure: pythonfmu 0.7 lists the outputs only, with no dependencies
    and no InitialUnknowns)."""
    root = ElementTree.parse(io.BytesIO(model_description)).getroot()
    names = [v.get("name") for v in root.iter("ScalarVariable")]
    if names != [v.name for v in variables]:
        raise BuildError(f"pythonfmu registered {names}, not the table's variables in order")
    for structure in root.findall("ModelStructure"):
        root.remove(structure)
    fmi2_model_structure(root, variables)
    ElementTree.indent(root)
    return ElementTree.tostring(root, encoding="UTF-8", xml_declaration=True)


def validate(fmu: Path) -> list[str]:
    """fmpy's validation problems for the FMU (empty when none)."""
    from fmpy.validation import validate_fmu

    return list(validate_fmu(str(fmu)))
