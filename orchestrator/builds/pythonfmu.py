"""Build the pythonfmu FMUs (build/RV6DOF.fmu, build/ThrustLaw.fmu) from fmu_src/, add units and structure.

The vehicle FMU packs the slave script, the `rv6dof` physics package, the US
1976 atmosphere table and the default aero database under resources/; the
thrust-law FMU packs fmu_src/ThrustLaw.py and the same package (its law is
rv6dof.thrust_law). Its modelDescription.xml gets the units, the ModelStructure
(orchestrator.builds.model_structure) and the package's version.
"""

import io
import json
import tempfile
import zipfile
from pathlib import Path
from xml.etree import ElementTree

from .. import __version__
from ..paths import ATMOSPHERE_TABLE
from .model_structure import fmi2_model_structure
from .package import BUILD_INFO, BuildError, install

# FMI 2.0 base-unit exponents of every unit the FMUs use.
BASE_UNITS = {
    "m": {"m": 1}, "kg": {"kg": 1}, "s": {"s": 1}, "rad": {"rad": 1}, "1": {},
    "kg.m2": {"kg": 1, "m": 2}, "m/s": {"m": 1, "s": -1}, "m/s2": {"m": 1, "s": -2},
    "rad/s": {"rad": 1, "s": -1}, "N": {"kg": 1, "m": 1, "s": -2},
    "Pa": {"kg": 1, "m": -1, "s": -2}, "m3/s2": {"m": 3, "s": -2},
}


def build_python_fmu(script: Path, package: Path, dest: Path, wanted: str, aero_database: Path | None,
                     variables) -> None:
    """Build the slave `script` with the physics `package` (and, for the vehicle, the atmosphere
    table and `aero_database`) into `dest`; `variables`: the slave's table."""
    from pythonfmu.builder import FmuBuilder

    with tempfile.TemporaryDirectory(prefix="trajmatch_build_") as folder:
        work = Path(folder)
        files = [package]
        if aero_database is not None:
            staged_db = work / "staging" / "example_sphere_cone.json"
            staged_db.parent.mkdir()
            staged_db.write_bytes(Path(aero_database).read_bytes())
            files += [ATMOSPHERE_TABLE, staged_db]
        raw = FmuBuilder.build_FMU(script, dest=work / "raw", project_files=files, needsExecutionTool=False)
        finished = work / dest.name
        _finish(raw, finished, wanted, aero_database, variables)
        install(finished, dest)


def _finish(raw: Path, out: Path, wanted: str, aero_database: Path | None, variables) -> None:
    """Copy the raw FMU, adding units, the ModelStructure and the package's version to
    modelDescription.xml, and the build info."""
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


def unit_definitions(unit_names) -> ElementTree.Element:
    """A UnitDefinitions element: each unit with its FMI base-unit exponents."""
    definitions = ElementTree.Element("UnitDefinitions")
    for name in sorted(unit_names):
        unit = ElementTree.SubElement(definitions, "Unit", name=name)
        if BASE_UNITS[name]:
            ElementTree.SubElement(unit, "BaseUnit", {k: str(v) for k, v in BASE_UNITS[name].items()})
    return definitions


def add_units(model_description: bytes, units: dict | None = None, version: str | None = None) -> bytes:
    """Declare UnitDefinitions and set the unit of every Real variable (units: name -> unit;
    default the vehicle's, rv6dof.interface.UNITS); set the model's version when given."""
    if units is None:
        from rv6dof.interface import UNITS

        units = UNITS

    root = ElementTree.parse(io.BytesIO(model_description)).getroot()
    if version is not None:
        root.set("version", version)
    position = [child.tag for child in root].index("CoSimulation") + 1
    root.insert(position, unit_definitions(set(units.values())))
    for variable in root.iter("ScalarVariable"):
        real = variable.find("Real")
        if real is not None:
            real.set("unit", units[variable.get("name", "")])
    ElementTree.indent(root)
    return ElementTree.tostring(root, encoding="UTF-8", xml_declaration=True)


def with_model_structure(model_description: bytes, variables) -> bytes:
    """pythonfmu's modelDescription.xml with the ModelStructure of `variables`, the slave's table
    (orchestrator.builds.model_structure: pythonfmu 0.7 lists the outputs only, with no dependencies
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
