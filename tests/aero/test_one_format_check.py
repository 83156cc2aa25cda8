"""The FMU's database loader and the database tools accept and reject the same
files with the same messages: both call rv6dof.aero_database.problems.

Before, the loader accepted five of the first six mutations below."""

import copy
import json
from pathlib import Path

import pytest

from orchestrator.aero.database import check_database
from orchestrator.aero.errors import AeroInputError
from rv6dof.aero_database import AeroDatabaseError, aero_table_from_dict

SHIPPED = Path(__file__).resolve().parents[2] / "models" / "aero" / "example_sphere_cone.json"


def _set(path, value):
    def mutate(data):
        *parents, last = path
        for key in parents:
            data = data[key]
        data[last] = value
    return mutate


def _delete(*path):
    def mutate(data):
        *parents, last = path
        for key in parents:
            data = data[key]
        del data[last]
    return mutate


MUTATIONS = {
    "positive roll damping": (_set(("coefficients", "C_lp", 4, 7), 0.3),
                              "coefficients.C_lp[4][7]: 0.3 must be <= 0 (roll damping)"),
    "normal force at zero alpha": (_set(("coefficients", "C_N", 2, 0), 0.01),
                                   "coefficients.C_N[2][0]: 0.01 must be 0 at alpha_total 0 deg"),
    "extra coefficient": (_set(("coefficients", "C_Y"), []), "coefficients.C_Y: unknown coefficient"),
    "no assumptions": (_delete("assumptions"), "assumptions: must be a list of strings"),
    "name not a string": (_set(("name",), 42), "name: 42 must be a string"),
    "missing reference area": (_delete("reference", "area_m2"), "reference.area_m2: missing"),
    "normal force at 180 deg": (_set(("coefficients", "C_N", 0, 180), -0.2),
                                "coefficients.C_N[0][180]: -0.2 must be 0 at alpha_total 180 deg"),
    "non-finite entry": (_set(("coefficients", "C_m", 1, 3), "nan"),
                         "coefficients.C_m[1][3]: 'nan' must be a finite number"),
    "huge entry": (_set(("coefficients", "C_A", 0, 0), 1e300),
                   "coefficients.C_A[0][0]: 1e+300 must be a number within +-10000.0"),
    "axis not uniform": (_set(("axes", "alpha_total_deg", 3), 3.7),
                         "axes.alpha_total_deg: must be uniform and increasing"),
    "wrong format": (_set(("format",), "other"), "format: 'other' must be 'trajmatch-aero'"),
    "short row": (_set(("coefficients", "C_mq", 5), [0.0] * 10),
                  "coefficients.C_mq[5]: has 10 entries, expected 181"),
}


@pytest.fixture(scope="module")
def shipped():
    return json.loads(SHIPPED.read_text(encoding="utf-8"))


@pytest.mark.parametrize("name", MUTATIONS)
def test_both_paths_reject_the_same_mutation_with_the_same_message(shipped, name):
    mutate, expected = MUTATIONS[name]
    data = copy.deepcopy(shipped)
    mutate(data)
    with pytest.raises(AeroDatabaseError) as loader:
        aero_table_from_dict(data, "db.json")
    with pytest.raises(AeroInputError) as tools:
        check_database(data, "db.json")
    assert f"db.json: {expected}" in str(loader.value)
    assert f"db.json: {expected}" in str(tools.value)
    assert str(loader.value) == str(tools.value)


def test_both_paths_accept_the_shipped_database(shipped):
    table = aero_table_from_dict(shipped, "db.json")
    checked = check_database(shipped, "db.json")
    assert table.n_alpha == len(checked.alpha_deg) and table.n_kn == len(checked.log10_knudsen)
