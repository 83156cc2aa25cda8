"""Build build/RV6DOF_native3.fmu: the native vehicle as an FMI 3.0 co-simulation FMU.

The same model code as build/RV6DOF_native.fmu (fmu_src/native/, the same
generated interface table) behind its own FMI 3 layer
(fmu_src/native/fmi3/fmi3_cosimulation.c), with a modelDescription.xml in FMI
3.0 form generated from rv6dof.interface (Float64/Boolean/String variables with
the FMI 2 FMU's names, value references, units and starts, plus the independent
variable `time` that FMI 3 requires) and sources/buildDescription.xml. Binaries
for every platform in orchestrator.fmi.toolchains whose compiler is installed:
x86_64-linux, x86_64-windows, x86_64-darwin, aarch64-linux, aarch64-darwin
(FMI 3's platform names; arm64 Macs have one only in FMI 3).
"""

import tempfile
import uuid
from pathlib import Path
from xml.etree import ElementTree

from ..paths import DEFAULT_AERO_DATABASE, NATIVE3_FMU
from .model_structure import OUTPUT_INITIAL, fmi3_model_structure
from .native_build import (
    CFLAGS,
    NATIVE_SOURCES,
    compiler,
    compiler_version,
    describe_units_logs_experiment,
    fmi_header_dir,
    native_inputs,
    slave_attributes,
    stage_vehicle,
    write_build_info,
)
from .native_package import (
    NativeBuildError,
    NativeBuildResult,
    compile_binaries,
    content_hash,
    existing,
    finish,
    toolchain_signature,
    up_to_date,
)
from .toolchains import TARGETS

MODEL_IDENTIFIER = NATIVE3_FMU.stem
FMI3_LAYER = NATIVE_SOURCES / "fmi3" / "fmi3_cosimulation.c"
FMI3_HEADERS = ("fmi3Functions.h", "fmi3FunctionTypes.h", "fmi3PlatformTypes.h")
_TYPES = {"Real": "Float64", "Boolean": "Boolean", "String": "String"}


def time_value_reference() -> int:
    """The independent variable's value reference: the first after the model's variables
    (generated into sources/fmi3_config.h, so it moves with rv6dof.interface and never collides)."""
    from rv6dof.interface import VALUE_REFERENCES

    return max(VALUE_REFERENCES.values()) + 1


def model_description(guid: str) -> bytes:
    """modelDescription.xml (FMI 3.0) of the vehicle: rv6dof.interface's variables and `time`."""
    from rv6dof.interface import UNITS, VARIABLES

    slave = slave_attributes()
    root = ElementTree.Element("fmiModelDescription", {
        "fmiVersion": "3.0", "modelName": MODEL_IDENTIFIER, "instantiationToken": guid,
        "description": slave["description"], "author": slave["author"], "version": slave["version"],
        "license": slave["license"], "generationTool": "trajmatch orchestrator.fmi.native3_build",
        "variableNamingConvention": "structured"})
    ElementTree.SubElement(root, "CoSimulation", {
        "modelIdentifier": MODEL_IDENTIFIER, "canHandleVariableCommunicationStepSize": "true",
        "canGetAndSetFMUState": "true", "canSerializeFMUState": "true", "hasEventMode": "false",
        "providesIntermediateUpdate": "false", "canReturnEarlyAfterIntermediateUpdate": "false"})
    describe_units_logs_experiment(root, set(UNITS.values()) | {"s"}, slave, "fmi3")
    variables = ElementTree.SubElement(root, "ModelVariables")
    for vr, v in enumerate(VARIABLES):
        attributes = {"name": v.name, "valueReference": str(vr), "description": v.description,
                      "causality": v.causality,
                      "variability": {"parameter": "fixed"}.get(v.causality,
                                                                "continuous" if v.kind == "Real" else "discrete")}
        if v.causality == "output":
            attributes["initial"] = OUTPUT_INITIAL   # no start (orchestrator.fmi.model_structure)
        elif v.kind == "Real":
            attributes["start"] = f"{float(v.default)!r}"
        if v.kind == "Real":
            attributes["unit"] = v.unit
        elif v.kind == "Boolean":
            attributes["start"] = "true" if v.default else "false"
        element = ElementTree.SubElement(variables, _TYPES[v.kind], attributes)
        if v.kind == "String":
            ElementTree.SubElement(element, "Start", value=str(v.default))
    ElementTree.SubElement(variables, "Float64", {
        "name": "time", "valueReference": str(time_value_reference()), "causality": "independent",
        "variability": "continuous", "unit": "s", "description": "simulation time"})
    fmi3_model_structure(root, VARIABLES)
    ElementTree.indent(root)
    return ElementTree.tostring(root, encoding="UTF-8", xml_declaration=True)


def build_description(c_files: list[str]) -> bytes:
    """sources/buildDescription.xml: every C file, C11, no FMA contraction (docs/native_fmu.md)."""
    root = ElementTree.Element("fmiBuildDescription", fmiVersion="3.0")
    configuration = ElementTree.SubElement(root, "BuildConfiguration", modelIdentifier=MODEL_IDENTIFIER)
    files = ElementTree.SubElement(configuration, "SourceFileSet", language="C11",
                                   compilerOptions="-ffp-contract=off -fno-fast-math")
    for name in c_files:
        ElementTree.SubElement(files, "SourceFile", name=name)
    ElementTree.SubElement(configuration, "Library", name="m")
    ElementTree.indent(root)
    return ElementTree.tostring(root, encoding="UTF-8", xml_declaration=True)


def source_hash(aero_database: Path = DEFAULT_AERO_DATABASE) -> str:
    """sha256 over the vehicle's inputs, the FMI 3 layer and headers, and every compiler's version."""
    files = [*native_inputs(aero_database), FMI3_LAYER, Path(__file__).resolve(),
             *(fmi_header_dir() / name for name in FMI3_HEADERS)]
    prefix = f"{MODEL_IDENTIFIER}\n{compiler_version(compiler())}\n{' '.join(CFLAGS)}\n"
    return content_hash(prefix + toolchain_signature(TARGETS), files)


def ensure_native3_fmu(dest: Path = NATIVE3_FMU, aero_database: Path = DEFAULT_AERO_DATABASE,
                       force: bool = False) -> NativeBuildResult:
    """Build `dest` (name RV6DOF_native3.fmu) unless it is up to date with its sources."""
    dest = Path(dest)
    if dest.stem != MODEL_IDENTIFIER:
        raise NativeBuildError(f"{dest}: the file name must be {MODEL_IDENTIFIER}.fmu (its modelIdentifier)")
    wanted = source_hash(aero_database)
    if up_to_date(dest, wanted, force):
        return existing(dest, wanted)
    guid = "{" + str(uuid.uuid5(uuid.NAMESPACE_URL, f"trajmatch:{MODEL_IDENTIFIER}:{wanted}")) + "}"
    with tempfile.TemporaryDirectory(prefix="trajmatch_native3_") as work:
        stage = Path(work) / "stage"
        sources = stage_vehicle(stage, guid, wanted, aero_database, FMI3_LAYER, FMI3_HEADERS)
        (sources / "fmi3_config.h").write_text(
            "/* Generated by orchestrator/fmi/native3_build.py: do not edit. */\n"
            "#ifndef RV_FMI3_CONFIG_H\n#define RV_FMI3_CONFIG_H\n"
            f"#define FMI3_TIME_VALUE_REFERENCE {time_value_reference()}u\n#endif\n", encoding="utf-8")
        platforms, missing = compile_binaries(stage, MODEL_IDENTIFIER, TARGETS, lambda t: t.fmi3)
        write_build_info(stage, wanted, aero_database, platforms, missing)
        (sources / "buildDescription.xml").write_bytes(build_description(sorted(p.name for p in sources.glob("*.c"))))
        (stage / "modelDescription.xml").write_bytes(model_description(guid))
        finish(stage, Path(work) / dest.name, dest)
    return NativeBuildResult(dest, wanted, True, platforms, missing)

