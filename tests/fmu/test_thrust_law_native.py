"""build/ThrustLaw_native.fmu against build/ThrustLaw.fmu (pythonfmu): the same variables,
outputs bit for bit, the same statuses and messages, each FMU in a fresh interpreter."""

import math
import random
import zipfile
from xml.etree import ElementTree

import pytest

from orchestrator.builds.package import validate
from orchestrator.builds.products import NATIVE_THRUST_LAW, THRUST_LAW, ensure
from orchestrator.paths import COMPONENT_FMUS


@pytest.fixture(scope="module")
def python_law():
    return ensure(THRUST_LAW).path


@pytest.fixture(scope="module")
def native_law():
    return ensure(NATIVE_THRUST_LAW).path


def _variables(fmu):
    with zipfile.ZipFile(fmu) as archive:
        root = ElementTree.fromstring(archive.read("modelDescription.xml"))
    return root, [(v.attrib, [(c.tag, c.attrib) for c in v]) for v in root.iter("ScalarVariable")]


def test_same_variables_as_the_pythonfmu_law_and_no_python_needed(python_law, native_law):
    python_root, python_variables = _variables(python_law)
    native_root, native_variables = _variables(native_law)
    assert native_variables == python_variables
    for tag in ("UnitDefinitions", "DefaultExperiment", "ModelStructure"):
        assert ElementTree.tostring(native_root.find(tag)) == ElementTree.tostring(python_root.find(tag)), tag
    assert native_root.find("CoSimulation").get("modelIdentifier") == NATIVE_THRUST_LAW.name
    assert native_root.find("CoSimulation").get("needsExecutionTool") == "false"
    assert validate(native_law) == []
    with zipfile.ZipFile(native_law) as archive:
        names = archive.namelist()
    assert not [n for n in names if n.endswith(".py")]
    assert {f"binaries/linux64/{NATIVE_THRUST_LAW.name}.so", "sources/thrust_law_model.c"} <= set(names)


def test_the_native_law_is_the_default_thrust_law_component(native_law):
    assert COMPONENT_FMUS["thrust_law"].resolve() == native_law.resolve()


def _program():
    """Steady and random inputs (saturated, pulling, vacuum), mode off, then every kind of bad input."""
    rng = random.Random(19)
    ops = [{"op": "instantiate", "name": "law"},
           {"op": "get", "name": "law"},                     # before initialisation: 0 N
           {"op": "init", "name": "law", "parameters": {"thrust_max": 1500.0}}]
    for _ in range(60):
        inputs = {"a_ref": rng.uniform(-80.0, 5.0), "F_Ax_aero": rng.uniform(-3000.0, 100.0),
                  "mass": rng.uniform(5.0, 16.0)}
        ops += [{"op": "set", "name": "law", "values": inputs}, {"op": "get", "name": "law"},
                {"op": "step", "name": "law", "count": 2, "size": 0.01}]
    # doStep away from the instance's time, NaN, or of a bad size: refused alike (rv6dof.communication)
    ops += [{"op": "step", "name": "law", "count": 1, "size": 0.01, "start": start} for start in (7.5, math.nan)]
    ops += [{"op": "step", "name": "law", "count": 1, "size": size} for size in (0.0, -0.01, math.nan, 2e9)]
    ops += [{"op": "set", "name": "law", "values": {"mass": 0.0}},           # stops the law
            {"op": "get", "name": "law"}, {"op": "step", "name": "law", "count": 2, "size": 0.01},
            {"op": "init", "name": "law", "reset": True, "parameters": {"mode": "off", "thrust_max": 1e4}},
            {"op": "set", "name": "law", "values": {"a_ref": -20.0, "F_Ax_aero": -2000.0, "mass": 15.0}},
            {"op": "get", "name": "law"}, {"op": "step", "name": "law", "count": 1, "size": 0.01},
            {"op": "init", "name": "law", "reset": True, "parameters": {"mode": "boost", "thrust_max": -1.0}},
            {"op": "get", "name": "law"}, {"op": "step", "name": "law", "count": 1, "size": 0.01},
            {"op": "init", "name": "law", "reset": True, "parameters": {"thrust_max": math.inf}},
            {"op": "step", "name": "law", "count": 1, "size": 0.01}]
    for bad in ({"a_ref": math.nan, "F_Ax_aero": math.inf, "mass": -math.inf}, {"mass": -2.5},
                {"F_Ax_aero": -math.inf}):
        ops += [{"op": "init", "name": "law", "reset": True, "parameters": {}},
                {"op": "set", "name": "law", "values": {"a_ref": -1.0, "F_Ax_aero": 0.0, "mass": 1.0, **bad}},
                {"op": "get", "name": "law"}, {"op": "step", "name": "law", "count": 2, "size": 0.01}]
    return ops


def test_native_law_flies_the_pythonfmu_law_bit_for_bit(run_probe, python_law, native_law):
    ops = _program()
    python, native = run_probe(ops, fmu=python_law), run_probe(ops, fmu=native_law)
    assert python["physics_file"] is not None and native["physics_file"] is None   # native: no Python model
    assert native["output_names"] == python["output_names"] == ["thrust"]
    assert native["report"] == python["report"]                   # statuses and thrust, float for float
    saturated = [r["outputs"][0] for r in python["report"] if r["op"] == "get" and r["outputs"][0] == 1500.0]
    produced = [r["outputs"][0] for r in python["report"] if r["op"] == "get" and 0.0 < r["outputs"][0] < 1500.0]
    assert saturated and produced                                 # the program covers both branches
    errors = [(entry["status"], entry["message"]) for entry in python["logs"] if entry["status"] >= 2]
    assert errors and [(e["status"], e["message"]) for e in native["logs"] if e["status"] >= 2] == errors
    assert ("law: parameter mode = 'boost' must be one of drag_compensation, off" in
            [message for _, message in errors])
    assert sum("is not this instance's time" in message for _, message in errors) == 2
    assert sum("communication step size" in message for _, message in errors) == 4
