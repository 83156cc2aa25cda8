"""Database generation, the shipped example database, and database checking."""

import copy
import json
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from orchestrator.aero.bridge import bridge_factor
from orchestrator.aero.coefficients import Reference, case_panels, coefficient_table, regime_models
from orchestrator.aero.database import (
    COEFFICIENTS,
    AeroInputError,
    check_database,
    dumps_database,
    generate_database,
    load_database_checked,
    write_database,
)
from orchestrator.aero.geometry import MeshSpec, TableSpec, load_geometry
from rv6dof.aero_database import load_aero_database
from tests.aero.problems import assert_names_every_problem, refusal

REPO = Path(__file__).resolve().parents[2]
GEOMETRY = REPO / "models" / "aero" / "example_geometry.yaml"
SHIPPED = REPO / "models" / "aero" / "example_sphere_cone.json"
ROUNDING = 1e-7  # coefficients are written rounded to 1e-7 (database.DECIMALS)


@pytest.fixture(scope="module")
def fresh():
    """A fresh generation from the shipped geometry (once per module), and its time (s)."""
    start = time.perf_counter()
    db = generate_database(load_geometry(GEOMETRY))
    elapsed = time.perf_counter() - start
    return json.loads(dumps_database(db)), elapsed


@pytest.fixture(scope="module")
def shipped():
    return json.loads(SHIPPED.read_text(encoding="utf-8"))


@pytest.mark.slow  # full example generation, about 12 s, shared by the next test
def test_generation_under_a_minute(fresh):
    assert fresh[1] < 60.0


@pytest.mark.slow
def test_shipped_database_is_current(fresh, shipped):
    """The bundled database equals a fresh generation from the bundled geometry."""
    db = fresh[0]
    assert db.keys() == shipped.keys()
    for key in db:
        if key != "coefficients":
            assert db[key] == shipped[key], key
    assert db["coefficients"].keys() == shipped["coefficients"].keys()
    for name, table in db["coefficients"].items():
        # One rounding unit: a value on a rounding boundary may round either way.
        np.testing.assert_allclose(shipped["coefficients"][name], table, rtol=0,
                                   atol=1.01 * ROUNDING, err_msg=name)


def test_shipped_size_and_shape(shipped):
    assert SHIPPED.stat().st_size < 2_000_000
    n_kn, n_alpha = len(shipped["axes"]["log10_knudsen"]), len(shipped["axes"]["alpha_total_deg"])
    assert (n_kn, n_alpha) == (61, 181)
    for name in COEFFICIENTS:
        assert np.shape(shipped["coefficients"][name]) == (n_kn, n_alpha)
    check_database(shipped, SHIPPED.name)


def test_shipped_format_fields(shipped):
    assert shipped["format"] == "trajmatch-aero" and shipped["version"] == 1
    assert shipped["reference"] == pytest.approx(
        {"area_m2": 0.19635, "length_m": 0.5, "moment_station_m": 0.91, "knudsen_length_m": 0.5},
        abs=5e-6)
    assert shipped["geometry"] == {"nose_radius_m": 0.05, "base_radius_m": 0.25, "length_m": 1.52}
    text = " ".join(shipped["assumptions"])
    for needle in ("lambda / 0.5 m", "Wilmoth", "T_w = 300 K", "V = 7000 m/s", "T_inf = 382.6 K",
                   "R = 321", "No skin friction", "0.91 m behind the nose", "Schaaf"):
        assert needle in text


def test_shipped_rows_are_the_bridged_limits(shipped):
    """Rows at and beyond the bridge limits equal the regime tables; between, the bridge."""
    case = load_geometry(GEOMETRY)
    coarse = case.with_mesh(MeshSpec(10, 40, 10, 32))
    ref, panels = Reference.from_case(coarse), case_panels(coarse)
    alpha = np.array(shipped["axes"]["alpha_total_deg"])
    cont, fm = (coefficient_table(m, panels, ref, alpha) for m in regime_models(coarse))
    lg = np.array(shipped["axes"]["log10_knudsen"])
    f = bridge_factor(lg)
    for name in ("C_A", "C_N", "C_m", "C_mq", "C_lp"):
        table = np.array(shipped["coefficients"][name])
        scale = np.abs(table).max()
        assert np.all(table[lg <= -3.0] == table[0]) and np.all(table[lg >= 1.0] == table[-1])
        # Coarse mesh as a check of the physics only: 2e-3 of the table's scale.
        assert np.allclose(table[0], cont[name], rtol=0, atol=2e-3 * scale)
        assert np.allclose(table[-1], fm[name], rtol=0, atol=2e-3 * scale)
        blend = table[0] + (table[-1] - table[0]) * f[:, None]
        assert np.allclose(table, blend, rtol=0, atol=2 * ROUNDING)
    c_n = np.array(shipped["coefficients"]["C_N"])
    assert np.all(c_n[:, 0] == 0.0) and np.all(c_n[:, -1] == 0.0)
    assert np.all(np.array(shipped["coefficients"]["C_l0"]) == 0.0)


def test_fmu_loader_accepts_shipped_database():
    table = load_aero_database(SHIPPED)
    c_a, c_n, *_ = table.coefficients(0.0, -4.0)
    assert c_a == pytest.approx(0.06875, abs=5e-6) and c_n == 0.0


def test_write_and_load_round_trip(tmp_path):
    case = load_geometry(GEOMETRY)
    small = replace(case, mesh=MeshSpec(4, 12, 4, 16), table=TableSpec(10.0, -3.0, 1.0, 0.5))
    db = generate_database(small)
    path = write_database(db, tmp_path / "sub" / "small.json")
    assert json.loads(path.read_text(encoding="utf-8")) == json.loads(json.dumps(db))
    loaded = load_database_checked(path)
    assert loaded.alpha_deg.tolist() == list(np.arange(0.0, 181.0, 10.0))
    assert loaded.log10_knudsen.tolist() == [-3.0, -2.5, -2.0, -1.5, -1.0, -0.5, 0.0, 0.5, 1.0]
    assert loaded.coefficients["C_A"].shape == (9, 19)
    assert loaded.moment_station_m == 0.91 and loaded.knudsen_length_m == 0.5


def _problems(data):
    return refusal(check_database, data, "db.json")


def test_malformed_database_names_every_field(shipped):
    bad = copy.deepcopy(shipped)
    bad["format"] = "other"
    bad["reference"]["length_m"] = -1
    del bad["coefficients"]["C_mq"]
    bad["coefficients"]["C_A"][3] = bad["coefficients"]["C_A"][3][:-1]
    bad["coefficients"]["C_m"][0][5] = "x"
    bad["coefficients"]["C_N"][2][0] = 0.1
    bad["coefficients"]["C_lp"][7][9] = 0.2
    bad["coefficients"]["C_X"] = []
    assert_names_every_problem(_problems(bad), (
        "db.json: format: 'other' must be 'trajmatch-aero'",
        "db.json: reference.length_m: -1 must be a number > 0",
        "db.json: coefficients.C_mq: missing",
        "db.json: coefficients.C_A[3]: has 180 entries, expected 181",
        "db.json: coefficients.C_m[0][5]: 'x' must be a finite number",
        "db.json: coefficients.C_N[2][0]: 0.1 must be 0 at alpha_total 0 deg",
        "db.json: coefficients.C_lp[7][9]: 0.2 must be <= 0",
        "db.json: coefficients.C_X: unknown coefficient",
    ))


def test_malformed_axes(shipped):
    bad = copy.deepcopy(shipped)
    bad["axes"]["alpha_total_deg"][3] = 3.5
    assert "axes.alpha_total_deg: must be uniform and increasing" in _problems(bad)
    bad = copy.deepcopy(shipped)
    bad["axes"]["alpha_total_deg"] = [0.0, 90.0]
    bad["coefficients"] = {k: [row[:2] for row in v] for k, v in bad["coefficients"].items()}
    assert "axes.alpha_total_deg: runs 0 to 90, must run 0 to 180" in _problems(bad)
    bad = copy.deepcopy(shipped)
    bad["axes"]["log10_knudsen"] = bad["axes"]["log10_knudsen"][:-1]
    assert "coefficients.C_A: has 61 rows, expected 60" in _problems(bad)


def test_a_database_that_is_no_object_is_refused():
    """(A file that cannot be read or parsed: tests/aero/test_errors.py.)"""
    with pytest.raises(AeroInputError, match="top level: expected a JSON object"):
        check_database([], "list.json")


@pytest.mark.slow  # about 5 s
def test_the_mars_probe_database_is_current():
    """models/aero/mars_probe.json (the Mars entry example's) equals a fresh generation."""
    folder = REPO / "models" / "aero"
    db = json.loads(dumps_database(generate_database(load_geometry(folder / "mars_probe_geometry.yaml"))))
    shipped_db = json.loads((folder / "mars_probe.json").read_text(encoding="utf-8"))
    assert {k: v for k, v in db.items() if k != "coefficients"} == {
        k: v for k, v in shipped_db.items() if k != "coefficients"}
    for name, table in db["coefficients"].items():
        np.testing.assert_allclose(shipped_db["coefficients"][name], table, rtol=0, atol=1.01 * ROUNDING,
                                   err_msg=name)
    check_database(shipped_db, "mars_probe.json")
