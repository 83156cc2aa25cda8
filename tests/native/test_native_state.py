"""Serialized FMU states of both native FMUs (FMI 2 and FMI 3): a checksum and field checks,
fmiError for anything else.

tests/native/state_corruption.py runs the real FMU (its shipped binary, through
fmpy) in its own process, so a crash fails the test instead of the runner. The
byte layout it corrupts comes from the FMU's own packed sources, compiled here:
the one envelope both layers use (state_envelope.h) and the model's part (slave.c).
"""

import json
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from orchestrator.builds.products import NATIVE3_VEHICLE, ensure
from orchestrator.builds.toolchains import host_compiler

SCRIPT = Path(__file__).with_name("state_corruption.py")
LAYOUT = r"""
#include "state_envelope.h"
#include "slave.c"
#include <stddef.h>
int main(void)
{
    printf("{\"header_size\": %zu, \"checksum_offset\": %zu, \"has_model\": %zu, \"max_step\": %zu, "
           "\"reals_max_step\": %zu}\n", sizeof(rv_state_header), offsetof(rv_state_header, checksum),
           offsetof(dynamic_part, has_model), offsetof(dynamic_part, max_step),
           offsetof(dynamic_part, reals) + RV_VR_max_step * sizeof(double));
    return 0;
}
"""
FMI_ERROR = 3   # fmi2Error and fmi3Error
LAYERS = {   # the layer's de-serialize and set functions, by FMU
    "native": ("fmi2DeSerializeFMUstate", "fmi2SetFMUstate"),
    "native3": ("fmi3DeserializeFMUState", "fmi3SetFMUState"),
}


def _layout(fmu: Path, work: Path) -> str:
    """Where the header, checksum, has_model and max_step lie in a serialized state of `fmu` (JSON)."""
    with zipfile.ZipFile(fmu) as archive:
        for name in archive.namelist():
            if name.startswith("sources/") and name.endswith((".c", ".h")):
                (work / Path(name).name).write_bytes(archive.read(name))
    source = work / "state_layout.c"   # beside a copy of the sources: its includes are theirs
    source.write_text(LAYOUT)
    others = [str(p) for p in sorted(work.glob("*.c"))
              if p.name not in ("slave.c", source.name, "cosimulation.c", "fmi2Functions.c", "fmi3Functions.c")]
    program = work / "layout"
    done = subprocess.run([*host_compiler(), "-std=c11", "-I", str(work), str(source), *others, "-o",
                           str(program), "-lm"], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    return subprocess.run([str(program)], capture_output=True, text=True, check=True, timeout=60).stdout


@pytest.fixture(scope="module", params=sorted(LAYERS))
def corruption(request, native_fmu_path, tmp_path_factory) -> dict:
    fmu = native_fmu_path if request.param == "native" else ensure(NATIVE3_VEHICLE).path
    layout = _layout(fmu, tmp_path_factory.mktemp(f"layout_{request.param}"))
    done = subprocess.run([sys.executable, str(SCRIPT), str(fmu), layout], capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 0, f"the FMU's process died (exit {done.returncode}): {done.stderr[-3000:]}"
    report = json.loads(done.stdout)
    deserialize, set_state = LAYERS[request.param]
    report["refused_by_checksum"] = f"{deserialize}: the FMU state's checksum does not match its bytes (corrupted)"
    report["refused_by_header"] = f"{deserialize}: not an FMU state of this FMU"
    report["not_restored"] = f"{set_state}: the FMU state was not restored"
    return report


def _refused_at_set(result, reason, corruption):
    assert (result["deserialize"], result["set"]) == (0, FMI_ERROR), result
    assert any(f"the FMU state is not one this FMU can be in: {reason}" in m for m in result["messages"]), result
    assert any(corruption["not_restored"] in m for m in result["messages"]), result


def test_the_good_state_restores_and_flies(corruption):
    assert {k: v for k, v in corruption["good"].items() if k != "messages"} == {
        "deserialize": 0, "set": 0, "step": 0}


def test_a_flipped_has_model_byte_is_refused(corruption):
    """Once accepted: the next doStep dereferenced a NULL table (SIGSEGV)."""
    flipped = corruption["has_model_flipped"]
    assert flipped["deserialize"] == FMI_ERROR and flipped["set"] is None
    assert any(corruption["refused_by_checksum"] in m for m in flipped["messages"])
    _refused_at_set(corruption["has_model_flipped_resealed"], "no model, yet not stopped", corruption)


def test_a_max_step_of_1e_300_is_refused(corruption):
    """Once accepted: float-to-integer overflow in the substep count, then "OK" without integrating."""
    assert corruption["max_step_tiny"]["deserialize"] == FMI_ERROR
    _refused_at_set(corruption["max_step_tiny_resealed"], "its max_step is not its parameter's", corruption)
    _refused_at_set(corruption["max_step_and_parameter_tiny_resealed"], "its parameters are not valid", corruption)


def test_every_single_byte_mutation_is_refused(corruption):
    """300 random single-byte changes anywhere in the state: the checksum (FNV-1a 64, which any
    one-byte change alters) or the header refuses each with fmi2Error / fmi3Error."""
    mutations = corruption["mutations"]
    assert len(mutations) == 300
    for result in mutations:
        assert result["deserialize"] == FMI_ERROR and result["set"] is None, result
        assert any(corruption["refused_by_checksum"] in m or corruption["refused_by_header"] in m
                   for m in result["messages"]), result


def test_forged_states_never_crash(corruption):
    """The same mutations with the checksum recomputed (a forgery): each is refused at
    fmi2SetFMUstate / fmi3SetFMUState, or restores a state that steps (OK or Discard) without a crash; the
    process surviving all 300 is the test. Bytes past a text's end or in the (rebuilt)
    flight model change nothing and are accepted."""
    results = corruption["resealed_mutations"]
    assert len(results) == 300
    for result in results:
        assert result["deserialize"] == 0, result
        assert result["set"] in (0, FMI_ERROR), result
        if result["set"] == 0:
            assert result["step"] in (0, 2), result
    assert any(result["set"] == FMI_ERROR for result in results)
