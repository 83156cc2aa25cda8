"""Build build/RV6DOF_native.fmu: the vehicle of build/RV6DOF.fmu compiled from C.

The C sources (fmu_src/native/) mirror the Python core function for function;
this module generates what they share with the Python FMU from
rv6dof.interface (one table for both FMUs): the modelDescription.xml (the same
ScalarVariables as pythonfmu writes) and interface_table.h/.c (value
references, defaults, limits). It converts the tables to the plain-text
resources the C code reads (see docs/native_fmu.md, "Resources"), compiles the
shared library with the system C compiler and packs the sources under
sources/. A content hash in resources/build_info.json skips unchanged builds.
"""

import ast
import hashlib
import json
import os
import shutil
import subprocess
import sys
import tempfile
import uuid
import zipfile
from dataclasses import dataclass
from pathlib import Path
from xml.etree import ElementTree

from .fmu_build import BASE_UNITS, BuildError, validate

PROJECT_ROOT = Path(__file__).resolve().parents[1]
NATIVE_SOURCES = PROJECT_ROOT / "fmu_src" / "native"
PHYSICS_PACKAGE = PROJECT_ROOT / "fmu_src" / "rv6dof"
SLAVE_SCRIPT = PROJECT_ROOT / "fmu_src" / "RV6DOF.py"
ATMOSPHERE_TABLE = PROJECT_ROOT / "models" / "atmosphere" / "us1976.csv"
DEFAULT_AERO_DATABASE = PROJECT_ROOT / "models" / "aero" / "example_sphere_cone.json"
MODEL_IDENTIFIER = "RV6DOF_native"
DEFAULT_NATIVE_FMU = PROJECT_ROOT / "build" / f"{MODEL_IDENTIFIER}.fmu"
BUILD_INFO = "resources/build_info.json"
ATMOSPHERE_RESOURCE = "us1976.txt"
AERO_FORMAT = "trajmatch-aero-native 1"
ATMOSPHERE_FORMAT = "trajmatch-atmosphere 1"
FMI_HEADERS = ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h")
CFLAGS = ("-std=c11", "-O2", "-ffp-contract=off", "-fno-fast-math", "-Wall", "-Wextra", "-Werror",
          "-fPIC", "-fvisibility=hidden")
"""No FMA contraction and no fast math: the C arithmetic is the Python core's, operation for operation."""
LOG_CATEGORIES = (
    ("logStatusWarning", "Log messages with fmi2Warning status."),
    ("logStatusDiscard", "Log messages with fmi2Discard status."),
    ("logStatusError", "Log messages with fmi2Error status."),
    ("logStatusFatal", "Log messages with fmi2Fatal status."),
    ("logAll", "Log all messages."),
)


class NativeBuildError(BuildError):
    """The native FMU could not be generated, compiled or validated."""


@dataclass(frozen=True)
class NativeBuildResult:
    path: Path
    source_hash: str
    rebuilt: bool


# ---- resources -------------------------------------------------------------------

def aero_database_text(table, source: str) -> str:
    """The converted form of a checked AeroTable that the C reader takes (numbers exact)."""
    from rv6dof.aero_database import COEFFICIENTS

    name = " ".join(str(table.name).split())
    lines = [AERO_FORMAT,
             f"# {name}: converted from {source} by `trajmatch aero convert` (docs/native_fmu.md)",
             f"geometry.length_m {table.vehicle_length!r}",
             f"reference.area_m2 {table.area!r}",
             f"reference.length_m {table.ref_length!r}",
             f"reference.moment_station_m {table.moment_station!r}",
             f"reference.knudsen_length_m {table.knudsen_length!r}",
             f"axes.alpha_total_deg.first {table.alpha0_deg!r}",
             f"axes.alpha_total_deg.step {table.dalpha_deg!r}",
             f"axes.alpha_total_deg.count {table.n_alpha}",
             f"axes.log10_knudsen.first {table.log_kn0!r}",
             f"axes.log10_knudsen.step {table.dlog_kn!r}",
             f"axes.log10_knudsen.count {table.n_kn}"]
    for coefficient, grid in zip(COEFFICIENTS, table.grids):
        lines.append(f"coefficients.{coefficient}  # {table.n_kn} rows (log10 Kn) of {table.n_alpha} (alpha)")
        lines += [" ".join(repr(float(v)) for v in row) for row in grid]
    return "\n".join(lines) + "\n"


def convert_aero_database(database: Path, output: Path) -> Path:
    """Check DATABASE.json with rv6dof.aero_database and write its converted form to output.

    Raises rv6dof.aero_database.AeroDatabaseError listing every problem.
    """
    from rv6dof.aero_database import load_aero_database

    table = load_aero_database(database)
    output = Path(output)
    output.write_text(aero_database_text(table, Path(database).name), encoding="utf-8")
    return output


def atmosphere_text(table, source: str) -> str:
    """The atmosphere table in the form the C reader takes (numbers exact)."""
    columns = (table.altitude_m, table.density_kg_m3, table.temperature_K, table.speed_of_sound_m_s,
               table.mean_free_path_m)
    lines = [ATMOSPHERE_FORMAT,
             f"# US Standard Atmosphere 1976 from {source} (rv6dof.atmosphere); SI units",
             f"rows {len(table.altitude_m)}",
             "altitude_m density_kg_m3 temperature_K speed_of_sound_m_s mean_free_path_m"]
    lines += [" ".join(repr(float(v)) for v in row) for row in zip(*columns)]
    return "\n".join(lines) + "\n"


# ---- generated interface -----------------------------------------------------------

def _c_string(text: str) -> str:
    return json.dumps(text)   # a JSON string literal is a valid C literal for this text


def interface_sources(guid: str, default_aero_file: str) -> dict[str, str]:
    """interface_table.h and interface_table.c from rv6dof.interface."""
    from rv6dof import interface

    reals = [v for v in interface.VARIABLES if v.kind == "Real"]
    index = interface.VALUE_REFERENCES
    if [index[v.name] for v in reals] != list(range(len(reals))):
        raise NativeBuildError("the Real variables must come first in rv6dof.interface.VARIABLES")
    states, observations = interface.STATE_OUTPUTS, interface.OBSERVATION_OUTPUTS
    header = [
        "/* Generated by orchestrator/native_build.py from fmu_src/rv6dof/interface.py: do not edit. */",
        "#ifndef RV_INTERFACE_TABLE_H", "#define RV_INTERFACE_TABLE_H", "",
        f"#define RV_GUID {_c_string(guid)}",
        f"#define RV_N_REALS {len(reals)}",
        f"#define RV_N_REAL_PARAMETERS {len(interface.REAL_PARAMETERS)}",
        f"#define RV_FIRST_STATE {index[states[0].name]}",
        f"#define RV_FIRST_OBSERVATION {index[observations[0].name]}",
    ]
    header += [f"#define RV_VR_{v.name} {index[v.name]}" for v in interface.VARIABLES]
    defaults = interface.DEFAULTS
    header += [
        f"#define RV_DEFAULT_INVERSE_SQUARE_GRAVITY {int(bool(defaults['inverse_square_gravity']))}",
        f"#define RV_DEFAULT_AERO_DATABASE {_c_string(defaults['aero_database'])}",
        f"#define RV_DEFAULT_AERO_FILE {_c_string(default_aero_file)}",
        f"#define RV_ATMOSPHERE_FILE {_c_string(ATMOSPHERE_RESOURCE)}",
        "#define RV_INITIAL_STATE_VRS " + ", ".join(
            f"RV_VR_{name}" for name in interface.INITIAL_STATE_PARAMETERS), "",
        "enum { RV_PARAMETER, RV_INPUT, RV_OUTPUT };", "",
        "/* One Real variable: limits inclusive; *_repr is Python's repr of the limit for messages. */",
        "typedef struct {", "    const char *name;", "    const char *unit;", "    int causality;",
        "    double start;", "    int has_lower, has_upper;", "    double lower, upper;",
        "    const char *lower_repr, *upper_repr;", "} rv_variable;", "",
        "extern const rv_variable RV_REAL_VARIABLES[RV_N_REALS];", "", "#endif", ""]
    causality = {"parameter": "RV_PARAMETER", "input": "RV_INPUT", "output": "RV_OUTPUT"}
    rows = []
    for v in reals:
        lower = "0.0" if v.lower is None else repr(float(v.lower))
        upper = "0.0" if v.upper is None else repr(float(v.upper))
        rows.append(f"    {{{_c_string(v.name)}, {_c_string(v.unit)}, {causality[v.causality]}, "
                    f"{float(v.default)!r}, {int(v.lower is not None)}, {int(v.upper is not None)}, "
                    f"{lower}, {upper}, {_c_string(repr(v.lower))}, {_c_string(repr(v.upper))}}},")
    source = ["/* Generated by orchestrator/native_build.py from fmu_src/rv6dof/interface.py: do not edit. */",
              '#include "interface_table.h"', "",
              "const rv_variable RV_REAL_VARIABLES[RV_N_REALS] = {", *rows, "};", ""]
    return {"interface_table.h": "\n".join(header), "interface_table.c": "\n".join(source)}


def _slave_attributes() -> dict:
    """author, description, version, license and default experiment of the Python slave class."""
    tree = ast.parse(SLAVE_SCRIPT.read_text(encoding="utf-8"))
    found = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.ClassDef) and node.name == "RV6DOF":
            for item in node.body:
                if isinstance(item, ast.Assign) and isinstance(item.targets[0], ast.Name):
                    key = item.targets[0].id
                    if isinstance(item.value, ast.Constant):
                        found[key] = item.value.value
                    elif isinstance(item.value, ast.Call) and key == "default_experiment":
                        found[key] = {k.arg: ast.literal_eval(k.value) for k in item.value.keywords}
    return found


def _real_text(value: float) -> str:
    return f"{value:.16g}"   # as pythonfmu writes a Real start value


def model_description(guid: str, source_files: list[str]) -> bytes:
    """modelDescription.xml of the native FMU: the Python FMU's variables, its own capabilities."""
    from rv6dof.interface import UNITS, VARIABLES

    slave = _slave_attributes()
    root = ElementTree.Element("fmiModelDescription", {
        "fmiVersion": "2.0", "modelName": MODEL_IDENTIFIER, "guid": guid,
        "generationTool": "trajmatch orchestrator.native_build", "variableNamingConvention": "structured",
        "description": slave["description"], "author": slave["author"], "license": slave["license"],
        "version": slave["version"]})
    cosimulation = ElementTree.SubElement(root, "CoSimulation", {
        "modelIdentifier": MODEL_IDENTIFIER, "needsExecutionTool": "false",
        "canHandleVariableCommunicationStepSize": "true", "canInterpolateInputs": "false",
        "maxOutputDerivativeOrder": "0", "canRunAsynchronuously": "false",
        "canBeInstantiatedOnlyOncePerProcess": "false", "canNotUseMemoryManagementFunctions": "false",
        "canGetAndSetFMUstate": "true", "canSerializeFMUstate": "true",
        "providesDirectionalDerivative": "false"})
    files = ElementTree.SubElement(cosimulation, "SourceFiles")
    for name in source_files:
        ElementTree.SubElement(files, "File", name=name)
    definitions = ElementTree.SubElement(root, "UnitDefinitions")
    for name in sorted(set(UNITS.values())):
        unit = ElementTree.SubElement(definitions, "Unit", name=name)
        if BASE_UNITS[name]:
            ElementTree.SubElement(unit, "BaseUnit", {k: str(v) for k, v in BASE_UNITS[name].items()})
    categories = ElementTree.SubElement(root, "LogCategories")
    for name, description in LOG_CATEGORIES:
        ElementTree.SubElement(categories, "Category", name=name, description=description)
    experiment = slave["default_experiment"]
    ElementTree.SubElement(root, "DefaultExperiment", {
        "startTime": str(float(experiment["start_time"])), "stopTime": str(float(experiment["stop_time"])),
        "stepSize": str(float(experiment["step_size"]))})
    variables = ElementTree.SubElement(root, "ModelVariables")
    outputs = []
    for vr, v in enumerate(VARIABLES):
        attributes = {"name": v.name, "valueReference": str(vr), "description": v.description,
                      "causality": v.causality,
                      "variability": {"parameter": "fixed"}.get(v.causality, "continuous")}
        if v.causality == "output":
            attributes["initial"] = "exact"
            outputs.append(vr + 1)
        element = ElementTree.SubElement(variables, "ScalarVariable", attributes)
        if v.kind == "Real":
            ElementTree.SubElement(element, "Real", start=_real_text(v.default), unit=v.unit)
        elif v.kind == "Boolean":
            ElementTree.SubElement(element, "Boolean", start="true" if v.default else "false")
        else:
            ElementTree.SubElement(element, "String", start=str(v.default))
    structure = ElementTree.SubElement(ElementTree.SubElement(root, "ModelStructure"), "Outputs")
    for index in outputs:
        ElementTree.SubElement(structure, "Unknown", index=str(index))
    ElementTree.indent(root)
    return ElementTree.tostring(root, encoding="UTF-8", xml_declaration=True)


# ---- compiling -------------------------------------------------------------------------

def fmi_header_dir() -> Path:
    """The FMI 2.0 headers shipped with fmpy."""
    import fmpy

    return Path(fmpy.__file__).parent / "c-code"


def compiler() -> str:
    cc = os.environ.get("CC", "gcc")
    if shutil.which(cc) is None:
        raise NativeBuildError(f"C compiler {cc!r} not found (set CC, or apt-get install -y gcc)")
    return cc


def compiler_version(cc: str) -> str:
    done = subprocess.run([cc, "--version"], capture_output=True, text=True, timeout=60)
    return (done.stdout.splitlines() or ["unknown"])[0]


def compile_library(sources: Path, output: Path, cc: str | None = None, extra: tuple = ()) -> None:
    """Compile every .c in `sources` into the shared library `output` (libc and libm only)."""
    cc = cc or compiler()
    files = sorted(str(p) for p in Path(sources).glob("*.c"))
    command = [cc, *CFLAGS, *extra, "-shared", "-I", str(sources), *files, "-o", str(output), "-lm"]
    done = subprocess.run(command, capture_output=True, text=True, timeout=600)
    if done.returncode != 0:
        raise NativeBuildError(f"{' '.join(command)}:\n{done.stderr[-4000:]}")


def _platform() -> str:
    if sys.platform.startswith("linux"):
        return "linux64"
    raise NativeBuildError(f"orchestrator.native_build compiles for linux64 only (this is {sys.platform}); "
                           "see docs/native_fmu.md for other platforms")


# ---- the FMU ---------------------------------------------------------------------------

def _inputs(aero_database: Path) -> list[Path]:
    files = sorted(NATIVE_SOURCES.glob("*.[ch]")) + sorted(PHYSICS_PACKAGE.glob("*.py"))
    files += [Path(__file__).resolve(), PROJECT_ROOT / "orchestrator" / "fmu_build.py", SLAVE_SCRIPT,
              ATMOSPHERE_TABLE, Path(aero_database)]
    return files + [fmi_header_dir() / name for name in FMI_HEADERS]


def source_hash(aero_database: Path = DEFAULT_AERO_DATABASE) -> str:
    """sha256 over the native FMU's inputs and the C compiler's version."""
    digest = hashlib.sha256(f"{compiler_version(compiler())}\n{' '.join(CFLAGS)}\n".encode())
    for path in _inputs(aero_database):
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


def stored_hash(fmu: Path) -> str | None:
    try:
        with zipfile.ZipFile(fmu) as archive:
            return json.loads(archive.read(BUILD_INFO))["source_hash"]
    except (OSError, KeyError, ValueError, zipfile.BadZipFile):
        return None


def ensure_native_fmu(dest: Path = DEFAULT_NATIVE_FMU, aero_database: Path = DEFAULT_AERO_DATABASE,
                      force: bool = False) -> NativeBuildResult:
    """Build `dest` unless it is already up to date with its sources."""
    dest = Path(dest)
    if dest.stem != MODEL_IDENTIFIER:
        raise NativeBuildError(f"{dest}: the file name must be {MODEL_IDENTIFIER}.fmu (its modelIdentifier)")
    wanted = source_hash(aero_database)
    if not force and dest.is_file() and stored_hash(dest) == wanted:
        return NativeBuildResult(dest, wanted, rebuilt=False)
    with tempfile.TemporaryDirectory(prefix="trajmatch_native_") as work:
        finished = Path(work) / dest.name
        build_native_fmu(finished, Path(work) / "stage", wanted, aero_database)
        problems = validate(finished)
        if problems:
            raise NativeBuildError("fmpy validate: " + "; ".join(problems))
        dest.parent.mkdir(parents=True, exist_ok=True)
        partial = dest.with_suffix(".fmu.partial")
        shutil.copyfile(finished, partial)
        os.replace(partial, dest)
    return NativeBuildResult(dest, wanted, rebuilt=True)


def build_native_fmu(output: Path, stage: Path, wanted: str, aero_database: Path) -> None:
    """Stage sources and resources, compile, and zip the FMU to `output`."""
    from rv6dof.aero_database import load_aero_database
    from rv6dof.assembly import DEFAULT_AERO_FILE
    from rv6dof.atmosphere import load_atmosphere_table

    guid = "{" + str(uuid.uuid5(uuid.NAMESPACE_URL, f"trajmatch:{MODEL_IDENTIFIER}:{wanted}")) + "}"
    default_aero = Path(DEFAULT_AERO_FILE).with_suffix(".txt").name
    sources, resources, binaries = stage / "sources", stage / "resources", stage / "binaries" / _platform()
    for folder in (sources, resources, binaries):
        folder.mkdir(parents=True)
    for path in sorted(NATIVE_SOURCES.glob("*.[ch]")):
        shutil.copyfile(path, sources / path.name)
    for name in FMI_HEADERS:
        shutil.copyfile(fmi_header_dir() / name, sources / name)
    for name, text in interface_sources(guid, default_aero).items():
        (sources / name).write_text(text, encoding="utf-8")
    (resources / ATMOSPHERE_RESOURCE).write_text(
        atmosphere_text(load_atmosphere_table(ATMOSPHERE_TABLE), ATMOSPHERE_TABLE.name), encoding="utf-8")
    (resources / default_aero).write_text(
        aero_database_text(load_aero_database(aero_database), Path(aero_database).name), encoding="utf-8")
    (resources / "build_info.json").write_text(json.dumps({
        "source_hash": wanted, "aero_database": Path(aero_database).name,
        "compiler": compiler_version(compiler()), "cflags": list(CFLAGS)}, indent=2), encoding="utf-8")
    compile_library(sources, binaries / f"{MODEL_IDENTIFIER}.so")
    c_files = sorted(p.name for p in sources.glob("*.c"))
    (stage / "modelDescription.xml").write_bytes(model_description(guid, c_files))
    with zipfile.ZipFile(output, "w", zipfile.ZIP_DEFLATED) as archive:
        for path in sorted(stage.rglob("*")):
            if path.is_file():
                archive.write(path, path.relative_to(stage).as_posix())
