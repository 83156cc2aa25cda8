"""Outputs declared as what they are (issue 30, item 1; FMI 2.0.5 2.2.7-2.2.8, FMI 3.0 2.4.8).

Every output of the five FMUs is computed at initialisation (Z = -h0, u = u0, ...), so it is
initial="calculated", has no start and is an InitialUnknown. Its dependencies say which inputs
it follows at the same communication point: of the vehicle only F_Ax, thrust_applied and
axial_specific_force (the thrust applied now, rv6dof.observations.propulsion_outputs) follow
`thrust`, every other output is a function of the state (dependencies=""); the law's `thrust`
follows its three inputs. A master that breaks loops on these sees none in the vehicle-law
coupling. The FMUs are checked against their declarations: setting an input after a step moves
exactly the outputs declared to follow it. Before the fix all 34 outputs were initial="exact"
with start 0 and declared no dependencies (each then depends on every input).
"""

import zipfile
from xml.etree import ElementTree

import pytest
from fmpy import read_model_description

from orchestrator.builds.package import validate
from orchestrator.builds.products import NATIVE3_VEHICLE, NATIVE_THRUST_LAW, THRUST_LAW, ensure

VEHICLE_FEEDTHROUGH = {"F_Ax", "thrust_applied", "axial_specific_force"}
"""The vehicle outputs that follow the input thrust within a communication point."""
LAW_INPUTS = {"a_ref", "F_Ax_aero", "mass"}


@pytest.fixture(scope="module")
def fmus(fmu_path, native_fmu_path):
    """Every FMU the project builds, by name."""
    return {"RV6DOF": fmu_path, "RV6DOF_native": native_fmu_path, "RV6DOF_native3": ensure(NATIVE3_VEHICLE).path,
            "ThrustLaw": ensure(THRUST_LAW).path, "ThrustLaw_native": ensure(NATIVE_THRUST_LAW).path}


def _root(fmu):
    with zipfile.ZipFile(fmu) as archive:
        return ElementTree.fromstring(archive.read("modelDescription.xml"))


def _declared(fmu) -> dict:
    """{output: (initial, has a start, dependencies by name or None when omitted, dependenciesKind)}
    and the names of the InitialUnknowns, read from the raw XML (FMI 2 or FMI 3)."""
    root = _root(fmu)
    if root.get("fmiVersion") == "2.0":
        variables = list(root.iter("ScalarVariable"))
        name_of = {str(i + 1): v.get("name") for i, v in enumerate(variables)}       # 1-based indices
        starts = {v.get("name"): any("start" in c.attrib for c in v) for v in variables}
        unknowns = root.find("ModelStructure/Outputs").findall("Unknown")
        initial = root.findall("ModelStructure/InitialUnknowns/Unknown")
        key = "index"
    else:
        variables = [v for v in root.find("ModelVariables")]
        name_of = {v.get("valueReference"): v.get("name") for v in variables}
        starts = {v.get("name"): "start" in v.attrib or v.find("Start") is not None for v in variables}
        unknowns = root.find("ModelStructure").findall("Output")
        initial = root.find("ModelStructure").findall("InitialUnknown")
        key = "valueReference"
    by_name = {v.get("name"): v for v in variables}
    outputs = {}
    for unknown in unknowns:
        name = name_of[unknown.get(key)]
        dependencies = unknown.get("dependencies")
        outputs[name] = (by_name[name].get("initial"), starts[name],
                         None if dependencies is None else {name_of[d] for d in dependencies.split()},
                         unknown.get("dependenciesKind"))
    return outputs, [name_of[u.get(key)] for u in initial]


@pytest.mark.parametrize("name", ["RV6DOF", "RV6DOF_native", "RV6DOF_native3", "ThrustLaw", "ThrustLaw_native"])
def test_outputs_are_calculated_initial_unknowns_with_their_dependencies(name, fmus):
    fmu = fmus[name]
    description = read_model_description(str(fmu))
    names = [v.name for v in description.modelVariables if v.causality == "output"]
    outputs, initial_unknowns = _declared(fmu)
    assert list(outputs) == names                   # every output, in order
    assert initial_unknowns == names                # FMI 2: sorted by index; FMI 3: by value reference
    if name.startswith("RV6DOF"):
        assert len(names) == 34
        expected = {n: {"thrust"} if n in VEHICLE_FEEDTHROUGH else set() for n in names}
    else:
        assert names == ["thrust"]
        expected = {"thrust": LAW_INPUTS}
    assert {n: o[2] for n, o in outputs.items()} == expected
    for output, (initial, has_start, dependencies, kind) in outputs.items():
        assert (initial, has_start) == ("calculated", False), output
        assert kind == (" ".join(["dependent"] * len(dependencies)) if dependencies else None), output   # one each
    assert validate(fmu) == []


def _after_initialisation(fmu, run_probe, tmp_path) -> dict:
    """Every output of `fmu` after instantiate, enter and exit initialisation mode, on its defaults
    (the FMI 2 FMUs in a fresh interpreter, tests/fmu/probe.py; the FMI 3 one here)."""
    description = read_model_description(str(fmu))
    names = [v.name for v in description.modelVariables if v.causality == "output"]
    if description.fmiVersion.startswith("2"):
        done = run_probe([{"op": "instantiate", "name": "a"}, {"op": "init", "name": "a"},
                          {"op": "get", "name": "a"}], fmu=fmu)
        assert done["output_names"] == names
        return dict(zip(names, done["report"][2]["outputs"], strict=True))
    from fmpy import extract
    from fmpy.fmi3 import FMU3Slave

    vr = {v.name: v.valueReference for v in description.modelVariables}
    slave = FMU3Slave(guid=description.guid, unzipDirectory=extract(str(fmu), str(tmp_path)),
                      modelIdentifier=description.coSimulation.modelIdentifier, instanceName="initial")
    slave.instantiate()
    slave.enterInitializationMode(startTime=0.0)
    slave.exitInitializationMode()
    values = dict(zip(names, slave.getFloat64([vr[n] for n in names]), strict=True))
    slave.terminate()
    slave.freeInstance()
    return values


@pytest.mark.parametrize("name", ["RV6DOF", "RV6DOF_native", "RV6DOF_native3", "ThrustLaw", "ThrustLaw_native"])
def test_after_initialisation_each_output_is_its_start_or_an_initial_unknown(name, fmus, run_probe, tmp_path):
    """FMI 2.0.5 2.2.7: an output with initial="exact" has its start when initialisation ends; one
    that does not is calculated, and is listed as an initial unknown. The vehicle's state is
    computed there (Z = -h0 = -121920 m, u = u0 ...), so most outputs are not their old start 0."""
    fmu = fmus[name]
    description = read_model_description(str(fmu))
    values = _after_initialisation(fmu, run_probe, tmp_path)
    _outputs, initial_unknowns = _declared(fmu)
    exact = {v.name: float(v.start) for v in description.modelVariables
             if v.causality == "output" and v.initial == "exact"}
    assert {n: values[n] for n in exact} == exact
    assert set(values) - set(exact) <= set(initial_unknowns)
    if name.startswith("RV6DOF"):
        assert values["Z"] == -121920.0
        assert sum(value != 0.0 for value in values.values()) >= 20


def _outputs_after_setting(run_probe, fmu, parameters, values) -> tuple[dict, dict]:
    """The outputs one step after initialisation, and again after setting `values` (no step)."""
    done = run_probe([{"op": "instantiate", "name": "a"}, {"op": "init", "name": "a", "parameters": parameters},
                      {"op": "step", "name": "a", "count": 1, "size": 0.01}, {"op": "get", "name": "a"},
                      {"op": "set", "name": "a", "values": values}, {"op": "get", "name": "a"}], fmu=fmu)
    names = done["output_names"]
    before, after = done["report"][3]["outputs"], done["report"][5]["outputs"]
    assert done["report"][2]["statuses"] == [0] and done["report"][4]["statuses"] == [0] * len(values)
    return dict(zip(names, before, strict=True)), dict(zip(names, after, strict=True))


def _moved(before: dict, after: dict) -> set:
    return {name for name in before if after[name] != before[name]}


@pytest.mark.parametrize("name", ["RV6DOF", "RV6DOF_native"])
def test_the_vehicle_outputs_that_follow_thrust_at_once_are_the_declared_ones(name, fmus, run_probe):
    """Thrust 0 -> 1000 N after the step: F_Ax rises by 1000 N exactly (the step's state is kept),
    the other 31 outputs do not move by a bit. The pythonfmu FMU and the native one alike."""
    before, after = _outputs_after_setting(run_probe, fmus[name], {}, {"thrust": 1000.0})
    assert _moved(before, after) == VEHICLE_FEEDTHROUGH == {n for n, o in _declared(fmus[name])[0].items() if o[2]}
    assert after["thrust_applied"] == 1000.0 and before["thrust_applied"] == 0.0
    assert after["F_Ax"] == before["F_Ax"] + 1000.0


def test_the_fmi3_vehicle_outputs_that_follow_thrust_are_the_declared_ones(fmus, tmp_path):
    from fmpy import extract
    from fmpy.fmi3 import FMU3Slave

    fmu = fmus["RV6DOF_native3"]
    description = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in description.modelVariables}
    names = [v.name for v in description.modelVariables if v.causality == "output"]
    slave = FMU3Slave(guid=description.guid, unzipDirectory=extract(str(fmu), str(tmp_path)),
                      modelIdentifier=description.coSimulation.modelIdentifier, instanceName="three")
    slave.instantiate()
    slave.enterInitializationMode(startTime=0.0)
    slave.exitInitializationMode()
    slave.doStep(0.0, 0.01)
    before = dict(zip(names, slave.getFloat64([vr[n] for n in names]), strict=True))
    slave.setFloat64([vr["thrust"]], [1000.0])
    after = dict(zip(names, slave.getFloat64([vr[n] for n in names]), strict=True))
    slave.terminate()
    slave.freeInstance()
    assert _moved(before, after) == VEHICLE_FEEDTHROUGH
    assert after["F_Ax"] == before["F_Ax"] + 1000.0


@pytest.mark.parametrize("name", ["ThrustLaw", "ThrustLaw_native"])
@pytest.mark.parametrize("changed", sorted(LAW_INPUTS))
def test_the_law_thrust_follows_each_input_at_once(name, changed, fmus, run_probe):
    """From a_ref -20 m/s^2, F_Ax_aero -2000 N, mass 15 kg (T = 1700 N): each input alone moves T."""
    start = {"a_ref": -20.0, "F_Ax_aero": -2000.0, "mass": 15.0}
    probe = [{"op": "instantiate", "name": "a"}, {"op": "init", "name": "a"},
             {"op": "set", "name": "a", "values": start}, {"op": "get", "name": "a"},
             {"op": "set", "name": "a", "values": {changed: start[changed] * 0.5}}, {"op": "get", "name": "a"}]
    done = run_probe(probe, fmu=fmus[name])
    thrust_before, thrust_after = done["report"][3]["outputs"][0], done["report"][5]["outputs"][0]
    values = {**start, changed: start[changed] * 0.5}
    assert thrust_before == 1700.0
    assert thrust_after == values["mass"] * values["a_ref"] - values["F_Ax_aero"]
