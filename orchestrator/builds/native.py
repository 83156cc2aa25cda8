"""Build the native FMUs (build/RV6DOF_native.fmu, RV6DOF_native3.fmu, ThrustLaw_native.fmu) from C.

A native FMU is one model's C sources (fmu_src/native/rv6dof/, the vehicle, which
mirrors the Python core function for function; fmu_src/native/thrust_law/) behind
the generic co-simulation layer (fmu_src/native/cosimulation.c) and that layer's
FMI 2 or FMI 3 functions (fmi2Functions.c, fmi3Functions.c). What it shares with
its Python twin is generated from the Python tables (rv6dof.interface,
rv6dof.thrust_law): the modelDescription.xml (the same variables, value
references, units and starts as pythonfmu writes; FMI 3 adds the independent
variable `time`) and the C variable table. The vehicle's tables are converted to
the plain-text resources the C code reads (docs/native_fmu.md, "Resources"). The
library is compiled for every platform whose compiler is installed
(orchestrator.builds.toolchains: a platform whose compiler is missing is left out,
and the build says so), and the sources are packed under sources/.
"""

import ast
import json
import shutil
import subprocess
import tempfile
import uuid
from pathlib import Path
from xml.etree import ElementTree

from .. import __version__
from ..io.native_tables import aero_database_text, atmosphere_text
from ..paths import ATMOSPHERE_TABLE, PROJECT_ROOT
from .model_structure import OUTPUT_INITIAL, fmi2_model_structure, fmi3_model_structure
from .package import BuildError, compile_binaries, finish
from .pythonfmu import unit_definitions
from .toolchains import COMMON_FLAGS, HOST_TARGET, TARGETS, fmi2_targets, fmi_header_dir, host_compiler, version

NATIVE_SOURCES = PROJECT_ROOT / "fmu_src" / "native"
"""The generic layer and what every model shares; each model in a folder of its own."""
FMI_FUNCTIONS = {2: "fmi2Functions.c", 3: "fmi3Functions.c"}
"""Each FMI version's functions over the generic layer, in fmu_src/native/."""
FMI_HEADERS = {2: ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h"),
               3: ("fmi3Functions.h", "fmi3FunctionTypes.h", "fmi3PlatformTypes.h")}
ATMOSPHERE_RESOURCE = "us1976.txt"
CFLAGS = COMMON_FLAGS + HOST_TARGET.flags
"""The host's flags (orchestrator.builds.toolchains): no FMA contraction and no fast math, so the C
arithmetic is the Python core's, operation for operation; link-time optimisation."""
LOG_CATEGORIES = (
    ("logStatusWarning", "Log messages with fmi2Warning status."),
    ("logStatusDiscard", "Log messages with fmi2Discard status."),
    ("logStatusError", "Log messages with fmi2Error status."),
    ("logStatusFatal", "Log messages with fmi2Fatal status."),
    ("logAll", "Log all messages."),
)
C_EARTH_MODELS = ("flat", "spherical", "wgs84", "nesc_sphere", "mars", "sphere", "ellipsoid")
"""The Earth models fmu_src/native/rv6dof/earth.c and body.c mirror (flat: no object), in
rv6dof.earth's order; the presets' constants are generated from rv6dof.bodies.PRESETS."""


def targets_of(fmi: int):
    """The platforms an FMU of FMI version `fmi` is compiled for (FMI 2 has no arm64 names)."""
    return fmi2_targets() if fmi == 2 else TARGETS


def source_files(fmi: int, model: str) -> list[Path]:
    """The C files of a native FMU of FMI version `fmi` and `model` (a folder of fmu_src/native/)."""
    other = FMI_FUNCTIONS[5 - fmi]
    shared = [p for p in sorted(NATIVE_SOURCES.glob("*.[ch]")) if p.name != other]
    return shared + sorted((NATIVE_SOURCES / model).glob("*.[ch]"))


def header_files(fmi: int) -> list[Path]:
    return [fmi_header_dir() / name for name in FMI_HEADERS[fmi]]


def compile_library(sources: Path, output: Path, extra: tuple = ()) -> None:
    """Compile every .c in `sources` into the shared library `output` for the host (libc and libm only)."""
    files = sorted(str(p) for p in Path(sources).glob("*.c"))
    command = [*host_compiler(), *CFLAGS, *extra, "-shared", "-I", str(sources), *files, "-o", str(output), "-lm"]
    done = subprocess.run(command, capture_output=True, text=True, timeout=600)
    if done.returncode != 0:
        raise BuildError(f"{' '.join(command)}:\n{done.stderr[-4000:]}")


# ---- generated variable tables ---------------------------------------------------------

def c_string(text: str) -> str:
    return json.dumps(text)   # a JSON string literal is a valid C literal for this text


def interface_sources(guid: str, default_aero_file: str) -> dict[str, str]:
    """interface_table.h and interface_table.c (the vehicle) from rv6dof.interface."""
    from rv6dof import bodies, earth, interface

    reals = [v for v in interface.VARIABLES if v.kind == "Real"]
    if earth.EARTH_MODELS != C_EARTH_MODELS:
        raise BuildError(f"rv6dof.earth.EARTH_MODELS is {earth.EARTH_MODELS}; the C twin "
                         f"(fmu_src/native/rv6dof/earth.c) mirrors {C_EARTH_MODELS}")
    index = interface.VALUE_REFERENCES
    if [index[v.name] for v in reals] != list(range(len(reals))):
        raise BuildError("the Real variables must come first in rv6dof.interface.VARIABLES")
    states, observations = interface.STATE_OUTPUTS, interface.OBSERVATION_OUTPUTS
    header = [
        "/* Generated by orchestrator/builds/native.py from fmu_src/rv6dof/interface.py: do not edit. */",
        "#ifndef RV_INTERFACE_TABLE_H", "#define RV_INTERFACE_TABLE_H", "", '#include "visibility.h"', "",
        "RV_INTERNAL_BEGIN", "",
        f"#define RV_GUID {c_string(guid)}",
        f"#define RV_N_REALS {len(reals)}",
        f"#define RV_N_REAL_PARAMETERS {len(interface.REAL_PARAMETERS)}",
        f"#define RV_FIRST_STATE {index[states[0].name]}",
        f"#define RV_FIRST_OBSERVATION {index[observations[0].name]}",
    ]
    header += [f"#define RV_VR_{v.name} {index[v.name]}" for v in interface.VARIABLES]
    defaults = interface.DEFAULTS
    header += [
        f"#define RV_DEFAULT_INVERSE_SQUARE_GRAVITY {int(bool(defaults['inverse_square_gravity']))}",
        f"#define RV_DEFAULT_AERO_DATABASE {c_string(str(defaults['aero_database']))}",
        f"#define RV_DEFAULT_AERO_FILE {c_string(default_aero_file)}",
        f"#define RV_DEFAULT_EARTH {c_string(str(defaults['earth']))}",
        "#define RV_EARTH_MODELS " + ", ".join(c_string(name) for name in earth.EARTH_MODELS),
        f"#define RV_N_EARTH_MODELS {len(earth.EARTH_MODELS)}",
        "#define RV_BODY_PRESETS " + ", ".join(
            f"{{{c_string(name)}, {{{b.a!r}, {b.flattening!r}, {b.gm!r}, {b.j2!r}, {b.omega!r}}}}}"
            for name, b in bodies.PRESETS.items()),
        f"#define RV_N_BODY_PRESETS {len(bodies.PRESETS)}",
        f"#define RV_ATMOSPHERE_FILE {c_string(ATMOSPHERE_RESOURCE)}",
        "#define RV_INITIAL_STATE_VRS " + ", ".join(
            f"RV_VR_{name}" for name in interface.INITIAL_STATE_PARAMETERS), "",
        "enum { RV_PARAMETER, RV_INPUT, RV_OUTPUT };", "",
        "/* One Real variable: limits inclusive; *_repr is Python's repr of the limit for messages. */",
        "typedef struct {", "    const char *name;", "    const char *unit;", "    int causality;",
        "    double start;", "    int has_lower, has_upper;", "    double lower, upper;",
        "    const char *lower_repr, *upper_repr;", "} rv_variable;", "",
        "extern const rv_variable RV_REAL_VARIABLES[RV_N_REALS];", "", "RV_INTERNAL_END", "", "#endif", ""]
    causality = {"parameter": "RV_PARAMETER", "input": "RV_INPUT", "output": "RV_OUTPUT"}
    rows = []
    for v in reals:
        lower = "0.0" if v.lower is None else repr(float(v.lower))
        upper = "0.0" if v.upper is None else repr(float(v.upper))
        rows.append(f"    {{{c_string(v.name)}, {c_string(v.unit)}, {causality[v.causality]}, "
                    f"{float(v.default)!r}, {int(v.lower is not None)}, {int(v.upper is not None)}, "
                    f"{lower}, {upper}, {c_string(repr(v.lower))}, {c_string(repr(v.upper))}}},")
    source = ["/* Generated by orchestrator/builds/native.py from fmu_src/rv6dof/interface.py: do not edit. */",
              '#include "interface_table.h"', "",
              "const rv_variable RV_REAL_VARIABLES[RV_N_REALS] = {", *rows, "};", ""]
    return {"interface_table.h": "\n".join(header), "interface_table.c": "\n".join(source)}


def thrust_law_sources(guid: str) -> dict[str, str]:
    """thrust_law_table.h and thrust_law_table.c from rv6dof.thrust_law."""
    from rv6dof.thrust_law import MODES, VARIABLES

    reals = [v for v in VARIABLES if v.kind == "Real"]
    if VARIABLES[:len(reals)] != tuple(reals) or [v.name for v in VARIABLES[len(reals):]] != ["mode"]:
        raise BuildError("rv6dof.thrust_law.VARIABLES: the Real variables must come first, then mode")
    thrust_max = next(v for v in VARIABLES if v.name == "thrust_max")
    if thrust_max.lower is None or thrust_max.upper is None:
        raise BuildError("rv6dof.thrust_law: thrust_max needs both limits (the C law checks them)")
    lower, upper = float(thrust_max.lower), float(thrust_max.upper)
    generated = "/* Generated by orchestrator/builds/native.py from fmu_src/rv6dof/thrust_law.py: do not edit. */"
    header = [generated, "#ifndef TL_THRUST_LAW_TABLE_H", "#define TL_THRUST_LAW_TABLE_H", "",
              '#include "visibility.h"', "", "RV_INTERNAL_BEGIN", "",   # hidden even under plain flags
              f"#define TL_GUID {c_string(guid)}", f"#define TL_N_REALS {len(reals)}"]
    header += [f"#define TL_VR_{v.name} {vr}" for vr, v in enumerate(VARIABLES)]
    header += [f"#define TL_DEFAULT_MODE {c_string(str(VARIABLES[-1].default))}",
               f"#define TL_N_MODES {len(MODES)}",
               f"#define TL_MODES_TEXT {c_string(', '.join(MODES))}",
               f"#define TL_THRUST_MAX_LOWER {lower!r}", f"#define TL_THRUST_MAX_UPPER {upper!r}",
               f"#define TL_THRUST_MAX_LOWER_REPR {c_string(repr(lower))}",
               f"#define TL_THRUST_MAX_UPPER_REPR {c_string(repr(upper))}", "",
               "extern const double TL_REAL_STARTS[TL_N_REALS];",
               f"extern const char *const TL_NAMES[{len(VARIABLES)}];",
               "extern const char *const TL_MODES[TL_N_MODES];", "", "RV_INTERNAL_END", "", "#endif", ""]
    source = [generated, '#include "thrust_law_table.h"', "",
              "const double TL_REAL_STARTS[TL_N_REALS] = {" + ", ".join(repr(float(v.default)) for v in reals) + "};",
              f"const char *const TL_NAMES[{len(VARIABLES)}] = {{"
              + ", ".join(c_string(v.name) for v in VARIABLES) + "};",
              "const char *const TL_MODES[TL_N_MODES] = {" + ", ".join(c_string(m) for m in MODES) + "};", ""]
    return {"thrust_law_table.h": "\n".join(header), "thrust_law_table.c": "\n".join(source)}


def time_value_reference() -> int:
    """FMI 3's independent variable's value reference: the first after the vehicle's variables
    (generated into sources/fmi3_config.h, so it moves with rv6dof.interface and never collides)."""
    from rv6dof.interface import VALUE_REFERENCES

    return max(VALUE_REFERENCES.values()) + 1


# ---- model descriptions ----------------------------------------------------------------

def slave_attributes(script: Path, class_name: str) -> dict:
    """author, description, license and default experiment of a Python slave class, and the
    version: the package's (__version__), as every FMU's."""
    tree = ast.parse(script.read_text(encoding="utf-8"))
    found: dict[str, object] = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.ClassDef) and node.name == class_name:
            for item in node.body:
                if isinstance(item, ast.Assign) and isinstance(item.targets[0], ast.Name):
                    key = item.targets[0].id
                    if isinstance(item.value, ast.Constant):
                        found[key] = item.value.value
                    elif isinstance(item.value, ast.Call) and key == "default_experiment":
                        found[key] = {k.arg: ast.literal_eval(k.value) for k in item.value.keywords}
    return {**found, "version": __version__}


def _describe_units_logs_experiment(root, unit_names, slave: dict, fmi: int) -> None:
    """UnitDefinitions, LogCategories (statuses named for FMI version `fmi`) and DefaultExperiment."""
    root.append(unit_definitions(unit_names))
    categories = ElementTree.SubElement(root, "LogCategories")
    for name, description in LOG_CATEGORIES:
        ElementTree.SubElement(categories, "Category", name=name, description=description.replace("fmi2", f"fmi{fmi}"))
    experiment = slave["default_experiment"]
    ElementTree.SubElement(root, "DefaultExperiment", {
        "startTime": str(float(experiment["start_time"])), "stopTime": str(float(experiment["stop_time"])),
        "stepSize": str(float(experiment["step_size"]))})


def model_description2(guid: str, source_files: list[str], identifier: str, variables, slave: dict) -> bytes:
    """modelDescription.xml (FMI 2.0) of a native FMU: the Python FMU's variables and attributes
    (`slave`), its own capabilities."""
    units = {v.name: v.unit for v in variables if v.kind == "Real"}
    root = ElementTree.Element("fmiModelDescription", {
        "fmiVersion": "2.0", "modelName": identifier, "guid": guid,
        "generationTool": "trajmatch orchestrator.builds.native", "variableNamingConvention": "structured",
        "description": slave["description"], "author": slave["author"], "license": slave["license"],
        "version": slave["version"]})
    cosimulation = ElementTree.SubElement(root, "CoSimulation", {
        "modelIdentifier": identifier, "needsExecutionTool": "false",
        "canHandleVariableCommunicationStepSize": "true", "canInterpolateInputs": "false",
        "maxOutputDerivativeOrder": "0", "canRunAsynchronuously": "false",
        "canBeInstantiatedOnlyOncePerProcess": "false", "canNotUseMemoryManagementFunctions": "false",
        "canGetAndSetFMUstate": "true", "canSerializeFMUstate": "true",
        "providesDirectionalDerivative": "false"})
    files = ElementTree.SubElement(cosimulation, "SourceFiles")
    for name in source_files:
        ElementTree.SubElement(files, "File", name=name)
    _describe_units_logs_experiment(root, set(units.values()), slave, 2)
    model_variables = ElementTree.SubElement(root, "ModelVariables")
    for vr, v in enumerate(variables):
        attributes = {"name": v.name, "valueReference": str(vr), "description": v.description,
                      "causality": v.causality,
                      "variability": {"parameter": "fixed"}.get(v.causality, "continuous")}
        if v.causality == "output":
            attributes["initial"] = OUTPUT_INITIAL   # no start (orchestrator.builds.model_structure)
        element = ElementTree.SubElement(model_variables, "ScalarVariable", attributes)
        if v.kind == "Real":
            start = {} if v.causality == "output" else {"start": f"{float(v.default):.16g}"}  # as pythonfmu
            ElementTree.SubElement(element, "Real", {**start, "unit": v.unit})
        elif v.kind == "Boolean":
            ElementTree.SubElement(element, "Boolean", start="true" if v.default else "false")
        else:
            ElementTree.SubElement(element, "String", start=str(v.default))
    fmi2_model_structure(root, variables)
    ElementTree.indent(root)
    return ElementTree.tostring(root, encoding="UTF-8", xml_declaration=True)


_TYPES3 = {"Real": "Float64", "Boolean": "Boolean", "String": "String"}


def model_description3(guid: str, identifier: str, variables, slave: dict) -> bytes:
    """modelDescription.xml (FMI 3.0) of a native FMU: the variables with the FMI 2 FMU's names,
    value references, units and starts, and `time`."""
    units = {v.name: v.unit for v in variables if v.kind == "Real"}
    root = ElementTree.Element("fmiModelDescription", {
        "fmiVersion": "3.0", "modelName": identifier, "instantiationToken": guid,
        "description": slave["description"], "author": slave["author"], "version": slave["version"],
        "license": slave["license"], "generationTool": "trajmatch orchestrator.builds.native",
        "variableNamingConvention": "structured"})
    ElementTree.SubElement(root, "CoSimulation", {
        "modelIdentifier": identifier, "canHandleVariableCommunicationStepSize": "true",
        "canGetAndSetFMUState": "true", "canSerializeFMUState": "true", "hasEventMode": "false",
        "providesIntermediateUpdate": "false", "canReturnEarlyAfterIntermediateUpdate": "false"})
    _describe_units_logs_experiment(root, set(units.values()) | {"s"}, slave, 3)
    model_variables = ElementTree.SubElement(root, "ModelVariables")
    for vr, v in enumerate(variables):
        attributes = {"name": v.name, "valueReference": str(vr), "description": v.description,
                      "causality": v.causality,
                      "variability": {"parameter": "fixed"}.get(v.causality,
                                                                "continuous" if v.kind == "Real" else "discrete")}
        if v.causality == "output":
            attributes["initial"] = OUTPUT_INITIAL   # no start (orchestrator.builds.model_structure)
        elif v.kind == "Real":
            attributes["start"] = f"{float(v.default)!r}"
        if v.kind == "Real":
            attributes["unit"] = v.unit
        elif v.kind == "Boolean":
            attributes["start"] = "true" if v.default else "false"
        element = ElementTree.SubElement(model_variables, _TYPES3[v.kind], attributes)
        if v.kind == "String":
            ElementTree.SubElement(element, "Start", value=str(v.default))
    ElementTree.SubElement(model_variables, "Float64", {
        "name": "time", "valueReference": str(time_value_reference()), "causality": "independent",
        "variability": "continuous", "unit": "s", "description": "simulation time"})
    fmi3_model_structure(root, variables)
    ElementTree.indent(root)
    return ElementTree.tostring(root, encoding="UTF-8", xml_declaration=True)


def build_description(identifier: str, c_files: list[str]) -> bytes:
    """sources/buildDescription.xml (FMI 3): every C file, C11, no FMA contraction (docs/native_fmu.md)."""
    root = ElementTree.Element("fmiBuildDescription", fmiVersion="3.0")
    configuration = ElementTree.SubElement(root, "BuildConfiguration", modelIdentifier=identifier)
    files = ElementTree.SubElement(configuration, "SourceFileSet", language="C11",
                                   compilerOptions="-ffp-contract=off -fno-fast-math")
    for name in c_files:
        ElementTree.SubElement(files, "SourceFile", name=name)
    ElementTree.SubElement(configuration, "Library", name="m")
    ElementTree.indent(root)
    return ElementTree.tostring(root, encoding="UTF-8", xml_declaration=True)


# ---- the FMU ---------------------------------------------------------------------------

def _vehicle_resources(resources: Path, aero_database: Path) -> str:
    """The vehicle's tables as the C code reads them; returns the default aero file's name."""
    from rv6dof.aero_database import load_aero_database
    from rv6dof.assembly import DEFAULT_AERO_FILE
    from rv6dof.atmosphere import load_atmosphere_table

    default_aero = Path(DEFAULT_AERO_FILE).with_suffix(".txt").name
    (resources / ATMOSPHERE_RESOURCE).write_text(
        atmosphere_text(load_atmosphere_table(ATMOSPHERE_TABLE), ATMOSPHERE_TABLE.name), encoding="utf-8")
    (resources / default_aero).write_text(
        aero_database_text(load_aero_database(aero_database), Path(aero_database).name), encoding="utf-8")
    return default_aero


def build_native_fmu(product, dest: Path, wanted: str, aero_database: Path | None) -> tuple[tuple[str, ...], str]:
    """Stage, compile, describe and install the native FMU `product` (orchestrator.builds.products)
    at `dest`; returns the platforms built and the text naming those left out."""
    identifier, fmi = product.name, product.fmi
    guid = "{" + str(uuid.uuid5(uuid.NAMESPACE_URL, f"trajmatch:{identifier}:{wanted}")) + "}"
    with tempfile.TemporaryDirectory(prefix="trajmatch_native_") as work:
        stage = Path(work) / "stage"
        sources, resources = stage / "sources", stage / "resources"
        for folder in (sources, resources):
            folder.mkdir(parents=True)
        for path in [*source_files(fmi, product.model), *header_files(fmi)]:
            shutil.copyfile(path, sources / path.name)
        if aero_database is not None:   # the vehicle, with its tables
            generated = interface_sources(guid, _vehicle_resources(resources, aero_database))
        else:
            generated = thrust_law_sources(guid)
        if fmi == 3:
            generated["fmi3_config.h"] = (
                "/* Generated by orchestrator/builds/native.py: do not edit. */\n"
                "#ifndef RV_FMI3_CONFIG_H\n#define RV_FMI3_CONFIG_H\n"
                f"#define FMI3_TIME_VALUE_REFERENCE {time_value_reference()}u\n#endif\n")
        for name, text in generated.items():
            (sources / name).write_text(text, encoding="utf-8")
        folder_name = (lambda t: str(t.fmi2)) if fmi == 2 else (lambda t: t.fmi3)
        platforms, missing = compile_binaries(stage, identifier, targets_of(fmi), folder_name)
        info = {"source_hash": wanted, "compiler": version(host_compiler()), "cflags": list(CFLAGS),
                "platforms": list(platforms), "missing": missing}
        if aero_database is not None:
            info["aero_database"] = Path(aero_database).name
        (resources / "build_info.json").write_text(json.dumps(info, indent=2), encoding="utf-8")
        c_files = sorted(p.name for p in sources.glob("*.c"))
        slave = slave_attributes(product.script, product.slave_class)
        if fmi == 2:
            description = model_description2(guid, c_files, identifier, product.variables(), slave)
        else:
            (sources / "buildDescription.xml").write_bytes(build_description(identifier, c_files))
            description = model_description3(guid, identifier, product.variables(), slave)
        (stage / "modelDescription.xml").write_bytes(description)
        finish(stage, Path(work) / dest.name, dest)
    return platforms, missing
