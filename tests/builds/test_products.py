"""orchestrator.builds.products: what `trajmatch build` makes, declared as data, and its one content hash."""

import pytest

from orchestrator.builds.native import NATIVE_SOURCES, source_files
from orchestrator.builds.package import BuildError, content_hash
from orchestrator.builds.products import (
    NATIVE3_VEHICLE,
    NATIVE_THRUST_LAW,
    NATIVE_VEHICLE,
    PRODUCTS,
    STEPPER,
    ensure,
    inputs,
)
from orchestrator.paths import BUILD, PROJECT_ROOT


def test_five_fmus_and_the_stepping_library_in_build_order():
    assert [p.path.name for p in PRODUCTS] == ["RV6DOF.fmu", "RV6DOF_native.fmu", "RV6DOF_native3.fmu",
                                               "ThrustLaw.fmu", "ThrustLaw_native.fmu", "trajmatch_stepper.so"]
    assert all(p.path.parent == BUILD and p.path.stem == p.name for p in PRODUCTS)


@pytest.mark.parametrize("fmi, model, own, other", [(2, "rv6dof", "fmi2Functions.c", "fmi3Functions.c"),
                                                   (3, "rv6dof", "fmi3Functions.c", "fmi2Functions.c"),
                                                   (2, "thrust_law", "fmi2Functions.c", "fmi3Functions.c")])
def test_a_native_fmu_is_the_generic_layer_its_fmi_functions_and_one_model(fmi, model, own, other):
    names = {p.relative_to(NATIVE_SOURCES).as_posix() for p in source_files(fmi, model)}
    assert {"cosimulation.c", "cosimulation.h", "state_envelope.c", own} <= names and other not in names
    models = {name.split("/")[0] for name in names if "/" in name}
    assert models == {model}


def test_every_input_exists_and_the_native_ones_hash_their_c_sources():
    for product in PRODUCTS:
        assert [p for p in inputs(product) if not p.is_file()] == [], product.name
    assert NATIVE_SOURCES / "rv6dof" / "slave.c" in inputs(NATIVE_VEHICLE)
    assert NATIVE_SOURCES / "rv6dof" / "slave.c" not in inputs(NATIVE_THRUST_LAW)
    assert NATIVE_SOURCES / "fmi3Functions.c" in inputs(NATIVE3_VEHICLE)
    assert NATIVE_SOURCES / "cosimulation.c" not in inputs(STEPPER)


def test_the_content_hash_is_over_each_file_s_project_path_and_bytes(tmp_path):
    inside = PROJECT_ROOT / "fmu_src" / "native" / "cosimulation.h"
    outside = tmp_path / "cosimulation.h"
    outside.write_bytes(inside.read_bytes())
    assert content_hash("x", [inside]) != content_hash("x", [outside])   # fmu_src/native/... against the name
    assert content_hash("x", [outside]) != content_hash("y", [outside])
    before = content_hash("x", [outside])
    outside.write_bytes(inside.read_bytes() + b" ")
    assert content_hash("x", [outside]) != before


def test_a_native_fmu_must_be_named_by_its_model_identifier(tmp_path):
    with pytest.raises(BuildError, match="the file name must be RV6DOF_native3.fmu"):
        ensure(NATIVE3_VEHICLE, tmp_path / "vehicle.fmu")
