"""orchestrator.ssp.write_ssp: what the archive holds, and the experiment it exports flown by
the ecos command-line engine, the ecos engine API and libcosim against fmpy."""

import os
import zipfile
from pathlib import Path
from xml.etree import ElementTree

import pytest

from orchestrator.fmi import ssp
from orchestrator.fmi.ssp import SSPError, write_ssp
from tests.fmi import hosts

COMPONENTS = {
    "target": {**hosts.FULL_WEIGHT, "inverse_square_gravity": True, "aero_database": ""},
    "candidate": hosts.CANDIDATE,
}
"""The example. The target's values are the FMU's defaults, so it flies the reference's target;
they cover all three value types (Real, Boolean, String)."""
NS = {prefix: uri for prefix, uri in ssp.NAMESPACES.items() if prefix != "osp"}


@pytest.fixture(scope="module")
def archive(fmu, tmp_path_factory):
    """(path, ParameterSet name) of the example exported with the FMU's default experiment."""
    start, stop, step = hosts.default_experiment(fmu)
    path = tmp_path_factory.mktemp("ssp") / "example.ssp"
    name = write_ssp(path, fmu, COMPONENTS, start_time=start, stop_time=stop, step_size=step)
    return path, name


def _schema(name):
    import fmpy.ssp
    from lxml import etree

    return etree.XMLSchema(file=str(Path(fmpy.ssp.__file__).parent / "schema" / name))


def _values(ssv: ElementTree.Element) -> dict:
    convert = {"Real": float, "Boolean": lambda text: text == "true", "String": str}
    values = {}
    for parameter in ssv.iterfind("ssv:Parameters/ssv:Parameter", NS):
        (typed,) = list(parameter)
        kind = typed.tag.rpartition("}")[2]
        values[parameter.get("name")] = convert[kind](typed.get("value"))
    return values


def test_archive_holds_the_fmu_the_structure_and_one_parameter_set(archive, fmu):
    from lxml import etree

    path, name = archive
    assert name == ssp.PARAMETER_SET_NAME
    with zipfile.ZipFile(path) as zipped:
        assert sorted(zipped.namelist()) == sorted([
            "SystemStructure.ssd", "resources/RV6DOF.fmu",
            "parameters/target.ssv", "parameters/candidate.ssv"])
        assert zipped.read("resources/RV6DOF.fmu") == fmu.read_bytes()
        files = {member: zipped.read(member) for member in zipped.namelist() if member.endswith(("ssd", "ssv"))}
    # SSP 1.0 schemas (as shipped with fmpy); ecos needs the literal prefixes ssd:, ssv:, ssc:.
    schemas = {"ssd": _schema("SystemStructureDescription.xsd"),
               "ssv": _schema("SystemStructureParameterValues.xsd")}
    for member, data in files.items():
        kind = member.rpartition(".")[2]
        schema = schemas[kind]
        assert schema.validate(etree.fromstring(data)), (member, schema.error_log)
        root_tag = {"ssd": b"<ssd:SystemStructureDescription ", "ssv": b"<ssv:ParameterSet "}[kind]
        assert root_tag in data
    ssd = ElementTree.fromstring(files["SystemStructure.ssd"])
    components = ssd.findall("ssd:System/ssd:Elements/ssd:Component", NS)
    assert [c.get("name") for c in components] == list(COMPONENTS)
    for component in components:
        assert component.get("source") == "resources/RV6DOF.fmu"
        (binding,) = component.findall("ssd:ParameterBindings/ssd:ParameterBinding", NS)
        ssv = ElementTree.fromstring(files[binding.get("source")])
        assert ssv.get("name") == name
        assert _values(ssv) == COMPONENTS[component.get("name")]      # exact round trip
    experiment = ssd.find("ssd:DefaultExperiment", NS)
    assert (float(experiment.get("startTime")), float(experiment.get("stopTime"))) == \
        hosts.default_experiment(fmu)[:2]
    step = experiment.find(".//{%s}FixedStepAlgorithm" % ssp.NAMESPACES["osp"])
    assert float(step.get("baseStepSize")) == hosts.default_experiment(fmu)[2]


def test_write_ssp_reports_every_problem_and_writes_nothing(fmu, tmp_path):
    path = tmp_path / "bad.ssp"
    bad = {"a.b": {}, "c": {"m": "heavy", "mass": 1.0, "inverse_square_gravity": 1,
                            "x_cm": float("nan"), "aero_database": 3.0}}
    with pytest.raises(SSPError) as error:
        write_ssp(path, fmu, bad, start_time=0.0, stop_time=0.0, step_size=-0.01)
    message = str(error.value)
    for expected in ("step_size = -0.01 must be > 0", "stop_time = 0.0 must be > start_time = 0.0",
                     "component name 'a.b'", "components.c.m = 'heavy' must be a finite number",
                     "the FMU has no parameter 'mass'",
                     "components.c.inverse_square_gravity = 1 must be a bool",
                     "components.c.x_cm = nan", "components.c.aero_database = 3.0 must be a str"):
        assert expected in message
    assert list(tmp_path.iterdir()) == []
    with pytest.raises(SSPError, match="non-empty mapping"):
        write_ssp(path, fmu, {}, start_time=0.0, stop_time=1.0, step_size=0.1)
    with pytest.raises(SSPError, match="not a readable FMU"):
        write_ssp(path, tmp_path / "missing.fmu", {"a": {}}, start_time=0.0, stop_time=1.0, step_size=0.1)


def test_write_ssp_replaces_the_archive_atomically(fmu, tmp_path, monkeypatch):
    path = tmp_path / "x.ssp"
    args = dict(start_time=0.0, stop_time=1.0, step_size=0.1)
    write_ssp(path, fmu, {"a": {"m": 1.0}}, **args)
    before = path.read_bytes()

    def interrupted(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", interrupted)
    with pytest.raises(OSError, match="disk full"):
        write_ssp(path, fmu, {"a": {"m": 2.0}}, **args)
    assert path.read_bytes() == before and sorted(tmp_path.iterdir()) == [path]
    monkeypatch.undo()
    write_ssp(path, fmu, {"a": {"m": 2.0}}, **args)
    with zipfile.ZipFile(path) as zipped:
        assert b'value="2.0"' in zipped.read("parameters/a.ssv")


def _ecos_text(value) -> str:
    """How the ecos CSV prints a value: reals "%f", booleans 0/1, strings as they are."""
    if isinstance(value, bool):
        return str(int(value))
    return value if isinstance(value, str) else "%f" % value


@pytest.mark.hosts
def test_ecos_cli_flies_the_archive_like_fmpy(ecos_cli, archive, reference, example, tmp_path):
    """ecos prints reals with C "%f" (6 decimals, std::to_string): its CSV must be the
    text of fmpy's values, digit for digit. That bounds the difference by 5e-7 absolute;
    the 1e-9 relative bound on the same archive is checked through the engine API below."""
    path, name = archive
    step, steps = example
    csv, _ = hosts.ecos_simulate(ecos_cli, path, name, steps * step, step, tmp_path)
    iterations, columns = hosts.read_ecos_csv(csv)
    assert iterations[:steps + 1] == list(range(steps + 1))
    for component, rows in reference["outputs"].items():
        for index, state in enumerate(hosts.STATES):
            expected = ["%f" % row[index] for row in rows]
            got = columns[component][state][:steps + 1]
            mismatches = [(n, e, g) for n, (e, g) in enumerate(zip(expected, got, strict=False)) if e != g]
            assert not mismatches, f"{component}.{state} (step, fmpy, ecos): {mismatches[:5]}"
        for key, value in COMPONENTS[component].items():      # the bound values, as ecos saw them
            assert set(columns[component][key]) == {_ecos_text(value)}, (component, key)


@pytest.mark.hosts
def test_ecos_cli_ignores_the_bindings_without_parameter_set(ecos_cli, archive, example, tmp_path):
    """Documents the pitfall: no --parameterSet, no parameters (candidate flies the defaults)."""
    path, _ = archive
    step, _ = example
    csv, _ = hosts.ecos_simulate(ecos_cli, path, None, 10 * step, step, tmp_path)   # >= 10 steps
    _, columns = hosts.read_ecos_csv(csv)
    assert set(columns["candidate"]["m"]) == {"%f" % hosts.FULL_WEIGHT["m"]}


@pytest.mark.hosts
def test_ecos_engine_flies_the_archive_like_fmpy(ecos_api, fmu, archive, reference, example, tmp_path):
    path, name = archive
    result = hosts.fly("ecos-ssp", fmu, {name: {} for name in COMPONENTS}, tmp_path,
                       ssp=str(path), parameter_set=name)
    hosts.assert_flies_like(reference, result, example[1])


@pytest.mark.hosts
def test_libcosim_flies_the_archive_like_fmpy(libcosim, fmu, archive, reference_ns, example, tmp_path):
    """libcosim applies the archive's bindings (it takes no parameter-set name)."""
    path, _ = archive
    result = hosts.fly("libcosim-ssp", fmu, {name: {} for name in COMPONENTS}, tmp_path,
                       ssp=str(path))
    hosts.assert_flies_like(reference_ns, result, example[1])
