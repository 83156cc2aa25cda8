"""The step size and times of the exported SSD, where each host reads them, and the FMU that
`trajmatch export-ssp --fmu` packs.

OMSimulator cannot be installed here (its PyPI package downloads its binary), so its two SSD
readers are re-enacted below, checked line by line against the source of OpenModelica/OMSimulator
(master, v3.0.0-167-g2940ef11, 2026-08; the 2.x reader is the same in v2.1.3):
- 2.x, C++ (src/OMSimulatorLib, the reader of oms_importFile): pugixml, which knows no
  namespaces, so element names are the literal strings of ssd/Tags.cpp ("ssd:System",
  "oms:SimulationInformation", ...): prefixes matter, URIs do not;
- 3.x, Python (src/OMSimulatorPython, the PyPI package): lxml with the prefix map of
  namespace.py: URIs matter, prefixes do not.
"""

import re
import shutil
import zipfile
from pathlib import Path
from xml.etree import ElementTree
from xml.parsers import expat

import pytest

from orchestrator.cli import main
from orchestrator.config.scenario import load_scenario
from orchestrator.fmi import ssp
from orchestrator.fmi.ssp import write_ssp

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "models" / "scenarios" / "example.yaml"
START, STOP, STEP = 0.25, 3.0, 0.005
"""Not OMSimulator's defaults (0, 1, 1e-3): what the readers find is what was written."""
OMS_DEFAULT_STEP = 1e-3
"""src/OMSimulatorLib/Flags.h, FlagStepSize "--stepSize" default "1e-3" (both versions)."""
OMS3_NAMESPACES = {
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    "oms": "https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd",
}
"""src/OMSimulatorPython/namespace.py, ns (its ssm and ssb entries play no part here)."""


@pytest.fixture(scope="module")
def ssd(fmu, tmp_path_factory) -> bytes:
    path = tmp_path_factory.mktemp("ssp_step") / "step.ssp"
    write_ssp(path, fmu, {"target": {}, "candidate": {"m": 14.0}},
              start_time=START, stop_time=STOP, step_size=STEP)
    with zipfile.ZipFile(path) as archive:
        return archive.read("SystemStructure.ssd")


def _without_oms_annotation(ssd: bytes) -> bytes:
    """The SSD as it was before the OMSimulator annotation (the control case)."""
    text, count = re.subn(rb'\s*<ssd:Annotations>\s*<ssc:Annotation type="org.openmodelica">.*?'
                          rb'</ssd:Annotations>', b"", ssd, flags=re.S)
    assert count == 1
    return text


# --- OMSimulator 2.x (C++) -------------------------------------------------------------------

class _Node:
    """A pugixml node as OMSimulatorLib uses it: name() is the literal qualified name,
    child(name) the FIRST child of that name (an empty, falsy node if none), and a missing
    attribute reads as "" (as_string) or the default, 0 unless given (as_double)."""

    def __init__(self, name: str = "", attributes: dict | None = None):
        self.name, self.attributes, self.children = name, attributes or {}, []

    def __bool__(self) -> bool:
        return bool(self.name)

    def child(self, name: str) -> "_Node":
        return next((c for c in self.children if c.name == name), _Node())

    def as_string(self, attribute: str) -> str:
        return self.attributes.get(attribute, "")

    def as_double(self, attribute: str, default: float = 0.0) -> float:
        text = self.attributes.get(attribute, "")
        return float(text) if text else default


def _pugi(data: bytes) -> _Node:
    """The document element, parsed without namespace processing, like pugixml."""
    parser = expat.ParserCreate()        # no namespace_separator: names stay "prefix:local"
    stack = [_Node("#document")]

    def start(name, attributes):
        node = _Node(name, attributes)
        stack[-1].children.append(node)
        stack.append(node)

    parser.StartElementHandler = start
    parser.EndElementHandler = lambda name: stack.pop()
    parser.Parse(data, True)
    (root,) = stack[0].children
    return root


def _oms_annotations(annotations: _Node) -> list[_Node]:
    """oms:* children of the org.openmodelica annotation, as Model.cpp getSystemType and
    System.cpp importFromSnapshot find them: only the FIRST ssc:Annotation is looked at."""
    annotation = annotations.child("ssc:Annotation")
    if not annotation or annotation.as_string("type") != "org.openmodelica":
        return []
    return (annotation.child("oms:Annotations") or annotation).children


def _oms2_import(data: bytes) -> dict:
    """What OMSimulator 2.x keeps of an SSD, or AssertionError where it logs an error.

    Re-enacts, in src/OMSimulatorLib: Model.cpp Model::importFromSnapshot (root children,
    ssd:DefaultExperiment startTime/stopTime as_double(0.0)/(1.0)) and getSystemType /
    getSystemTypeHelper; System.cpp System::importFromSnapshot (children of ssd:System,
    ssd:Annotations -> oms:SimulationInformation); ComponentFMUCS.cpp
    ComponentFMUCS::NewComponent (children of ssd:Component); SystemWC.cpp
    SystemWC::importFromSSD_SimulationInformation (oms:FixedStepMaster description, stepSize,
    relativeTolerance; setSolverMethod accepts oms-ma, oms-mav, oms-mav2 only). Defaults:
    System.cpp constructor (Flags.h), System.h relativeTolerance 1e-4.
    """
    root = _pugi(data)
    assert root.name == "ssd:SystemStructureDescription"
    version = root.as_string("version")
    assert version == "1.0"
    kept: dict = {"startTime": 0.0, "stopTime": 1.0, "stepSize": OMS_DEFAULT_STEP,
                  "relativeTolerance": 1e-4, "solver": "oms-ma", "components": []}
    for node in root.children:
        assert node.name in ("ssd:System", "ssd:Units", "ssd:Enumerations", "ssd:DefaultExperiment"), \
            f"wrong xml schema detected: {node.name}"
        if node.name == "ssd:DefaultExperiment":
            kept["startTime"] = node.as_double("startTime", 0.0)
            kept["stopTime"] = node.as_double("stopTime", 1.0)
        elif node.name == "ssd:System":
            kept["system_type"] = _oms2_system_type(node)
            _oms2_system(node, kept)
    return kept


def _oms2_system_type(system: _Node) -> str:
    kind = "wc"
    for node in system.children:
        if node.name != "ssd:Annotations":
            continue
        for information in _oms_annotations(node):
            if information.name == "oms:SimulationInformation":
                if information.child("oms:VariableStepSolver").as_string("description"):
                    kind = "sc"
                elif information.child("oms:FixedStepMaster").as_string("description"):
                    kind = "wc"
    return kind


def _oms2_system(system: _Node, kept: dict) -> None:
    allowed = ("ssd:ElementGeometry", "ssd:ParameterBindings", "ssd:Connections", "ssd:Connectors",
               "ssd:Elements", "ssd:Annotations")
    for node in system.children:
        assert node.name in allowed, f"wrong xml schema detected: {node.name}"
        if node.name == "ssd:Elements":
            for component in node.children:
                assert component.name == "ssd:Component"
                for child in component.children:
                    assert child.name in ("ssd:Connectors", "ssd:ElementGeometry", "ssd:ParameterBindings"), \
                        f"ComponentFMUCS::NewComponent: wrong xml schema detected: {child.name}"
                kept["components"].append(component.as_string("name"))
        elif node.name == "ssd:Annotations":
            for information in _oms_annotations(node):
                if information.name == "oms:SimulationInformation":
                    _oms2_simulation_information(information, kept)


def _oms2_simulation_information(information: _Node, kept: dict) -> None:
    solver = ""
    master = information.child("oms:FixedStepMaster")
    if master:
        solver = master.as_string("description")
        kept["stepSize"] = master.as_double("stepSize")
        kept["relativeTolerance"] = master.as_double("relativeTolerance")
    variable = information.child("oms:VariableStepMaster")
    if variable:
        solver = variable.as_string("description")
        kept["stepSize"] = variable.as_double("maximumStepSize")
    assert solver in ("oms-ma", "oms-mav", "oms-mav2"), \
        f"Failed to import oms:SimulationInformation (setSolverMethod({solver!r}))"
    kept["solver"] = solver


def test_omsimulator_2_reads_the_step_and_times(ssd):
    """OMSimulator 2.x (OpenModelica/OMSimulator, src/OMSimulatorLib/SystemWC.cpp
    SystemWC::importFromSSD_SimulationInformation, System.cpp System::importFromSnapshot,
    Model.cpp Model::importFromSnapshot, ssd/Tags.cpp): the step from
    ssd:System/ssd:Annotations/ssc:Annotation[@type="org.openmodelica"]/oms:Annotations/
    oms:SimulationInformation/oms:FixedStepMaster/@stepSize (seconds), the times from
    ssd:DefaultExperiment; nothing it rejects (a component's annotation would be)."""
    kept = _oms2_import(ssd)
    assert kept == {"startTime": START, "stopTime": STOP, "stepSize": STEP, "relativeTolerance": 1e-4,
                    "solver": "oms-ma", "system_type": "wc", "components": ["target", "candidate"]}
    information = _pugi(ssd).child("ssd:System").child("ssd:Annotations").child("ssc:Annotation") \
        .child("oms:Annotations").child("oms:SimulationInformation")
    assert information.child("oms:FixedStepMaster").as_double("absoluteTolerance") == 1e-4  # v2.1.3 reads it
    # Control: without the annotation it silently keeps its default step.
    assert _oms2_import(_without_oms_annotation(ssd))["stepSize"] == OMS_DEFAULT_STEP


# --- OMSimulator 3.x (Python) ----------------------------------------------------------------

def _oms3_simulation_information(node) -> list[dict]:
    """src/OMSimulatorPython/utils.py parseSimulationInformation, as written there."""
    annotations = node.find("ssd:Annotations", namespaces=OMS3_NAMESPACES)
    if annotations is None:
        return []
    found = []
    for annotation in annotations.findall("ssc:Annotation", namespaces=OMS3_NAMESPACES):
        if annotation.get("type") == "org.openmodelica":
            oms = annotation.find("oms:Annotations", namespaces=OMS3_NAMESPACES)
            if oms is not None:
                found += [dict(s.attrib) for s in oms.findall("oms:SimulationInformation",
                                                               namespaces=OMS3_NAMESPACES)]
    return found


def _oms3_import(data: bytes) -> dict:
    """The simulation unit and times OMSimulator 3.x makes of an SSD: ssd.py SSD.importFromNode
    (utils.py parseDefaultExperiment, parseElements: a component's solver is the name of its
    own oms:SimulationInformation), system.py System.importFromNode (system.solvers),
    System.processElements (a CS component without solver gets "oms_ma_default", appended
    as {"name", "method": "oms_ma"} unless a solver of that name exists), System.generateJson
    (the unit's solver settings), instantiated_model.py (method oms_ma: setSolver, then
    setFixedStepSize(float(fixedStepSize)) if given; else the C library's default)."""
    root = ElementTree.fromstring(data)
    system = root.find("ssd:System", namespaces=OMS3_NAMESPACES)
    solvers = _oms3_simulation_information(system)
    groups: dict[str, list[str]] = {}
    for component in system.iterfind("ssd:Elements/ssd:Component", namespaces=OMS3_NAMESPACES):
        own = [info.get("name") for info in _oms3_simulation_information(component)]
        solver = own[-1] if own else None
        if solver is None:
            solver = "oms_ma_default"
            if not any(s.get("name") == solver for s in solvers):
                solvers.append({"name": solver, "method": "oms_ma"})
        groups.setdefault(solver, []).append(component.get("name"))
    assert len(groups) == 1, groups          # one unit: the root system takes its solver
    ((name, components),) = groups.items()
    config = next(s for s in solvers if s.get("name") == name)
    step = config.get("fixedStepSize")
    experiment = root.find("ssd:DefaultExperiment", namespaces=OMS3_NAMESPACES)
    return {"method": config.get("method"), "stepSize": OMS_DEFAULT_STEP if step is None else float(step),
            "startTime": float(experiment.get("startTime")), "stopTime": float(experiment.get("stopTime")),
            "components": components}


def test_omsimulator_3_reads_the_step_and_times(ssd):
    """OMSimulator 3.x (OpenModelica/OMSimulator, src/OMSimulatorPython/utils.py
    parseSimulationInformation and parseDefaultExperiment, system.py System.processElements
    and generateJson, instantiated_model.py): the attributes of
    ssd:System/.../oms:SimulationInformation, with the oms: URI of namespace.py, as the
    solver "oms_ma_default" that every component without a solver annotation flies with:
    method oms_ma, fixedStepSize in seconds."""
    assert ssp.NAMESPACES["oms"] == OMS3_NAMESPACES["oms"]
    assert _oms3_import(ssd) == {"method": "oms_ma", "stepSize": STEP, "startTime": START,
                                 "stopTime": STOP, "components": ["target", "candidate"]}
    assert _oms3_import(_without_oms_annotation(ssd))["stepSize"] == OMS_DEFAULT_STEP   # control


def test_every_step_carrier_is_where_ssp_allows_annotations(ssd):
    """SSP 1.0 schema (as fmpy ships it; OMSimulator 3.x validates against its own copy of the
    same): ssd:Annotations closes ssd:System and ssd:DefaultExperiment, and an ssc:Annotation
    holds one element (xs:any, maxOccurs 1, processContents lax). Both carriers say the same."""
    import fmpy.ssp
    from lxml import etree

    schema = etree.XMLSchema(file=str(Path(fmpy.ssp.__file__).parent / "schema"
                                      / "SystemStructureDescription.xsd"))
    assert schema.validate(etree.fromstring(ssd)), schema.error_log
    root = _pugi(ssd)
    system = root.child("ssd:System")
    assert system.children[-1].name == "ssd:Annotations"
    for annotations in (system.child("ssd:Annotations"), root.child("ssd:DefaultExperiment").child("ssd:Annotations")):
        for annotation in annotations.children:
            assert annotation.name == "ssc:Annotation" and len(annotation.children) == 1
    osp = root.child("ssd:DefaultExperiment").child("ssd:Annotations").child("ssc:Annotation")
    assert osp.as_string("type") == "com.opensimulationplatform"
    assert osp.child("osp:Algorithm").child("osp:FixedStepAlgorithm").as_double("baseStepSize") == STEP
    assert _oms2_import(ssd)["stepSize"] == _oms3_import(ssd)["stepSize"] == STEP


# --- export-ssp --fmu ------------------------------------------------------------------------

def _model_identifier(fmu_bytes_or_path) -> str:
    with zipfile.ZipFile(fmu_bytes_or_path) as fmu:
        description = ElementTree.fromstring(fmu.read("modelDescription.xml"))
    (cosimulation,) = description.iter("CoSimulation")
    return cosimulation.get("modelIdentifier")


@pytest.mark.parametrize("choice", ["native", "python", "path"])
def test_export_ssp_packs_the_fmu_chosen_with_fmu(choice, request, tmp_path):
    """--fmu native packs build/RV6DOF_native.fmu, python build/RV6DOF.fmu, a path that file:
    the archive's one FMU has their bytes and modelIdentifier, and every component uses it;
    the OMSimulator step is the scenario's experiment step, the times its experiment's."""
    import io

    if choice == "path":
        chosen = tmp_path / "Mine.fmu"
        shutil.copyfile(request.getfixturevalue("fmu_path"), chosen)
    else:
        chosen = request.getfixturevalue({"native": "native_fmu_path", "python": "fmu_path"}[choice])
    argument = str(chosen) if choice == "path" else choice
    archive = tmp_path / "chosen.ssp"
    assert main(["export-ssp", str(EXAMPLE), "--fmu", argument, "-o", str(archive)]) == 0
    with zipfile.ZipFile(archive) as zipped:
        fmus = [member for member in zipped.namelist() if member.endswith(".fmu")]
        assert fmus == [f"resources/{chosen.name}"]
        packed = zipped.read(fmus[0])
        ssd = zipped.read("SystemStructure.ssd")
    assert packed == chosen.read_bytes()
    assert _model_identifier(io.BytesIO(packed)) == _model_identifier(chosen) == \
        {"native": "RV6DOF_native", "python": "RV6DOF", "path": "RV6DOF"}[choice]
    components = _pugi(ssd).child("ssd:System").child("ssd:Elements").children
    assert {c.as_string("source") for c in components} == {fmus[0]}
    experiment = load_scenario(EXAMPLE).experiment
    kept, kept3 = _oms2_import(ssd), _oms3_import(ssd)
    assert kept["stepSize"] == kept3["stepSize"] == experiment.step
    assert kept["startTime"] == kept3["startTime"] == 0.0
    assert kept["stopTime"] == kept3["stopTime"] and 0.0 < kept["stopTime"] <= experiment.max_time
