"""Geometry file parsing and the derived sphere-cone shape.

Reference values: models/aero/README.md, "Reference values and closed forms"
(example vehicle; docs/method.md, Table 1).
"""

import copy
import math
from pathlib import Path

import pytest
import yaml

from orchestrator.aero.geometry import cone_half_angle, load_geometry, parse_geometry
from tests.aero.problems import assert_names_every_problem, refusal

REPO = Path(__file__).resolve().parents[2]
EXAMPLE = REPO / "models" / "aero" / "example_geometry.yaml"


@pytest.fixture(scope="module")
def raw():
    return yaml.safe_load(EXAMPLE.read_text(encoding="utf-8"))


def test_example_shape_matches_reference():
    g = load_geometry(EXAMPLE).geometry
    # Quoted to 4 digits: th_c = 7.730 deg; tangency r = 4.95 cm, 4.33 cm behind the nose.
    assert math.degrees(g.cone_half_angle_rad) == pytest.approx(7.730, abs=5e-4)
    assert g.tangency_radius_m == pytest.approx(0.0495, abs=5e-5)
    assert g.tangency_station_m == pytest.approx(0.0433, abs=5e-5)
    apex = g.tangency_station_m - g.tangency_radius_m / math.tan(g.cone_half_angle_rad)
    assert apex == pytest.approx(-0.3217, abs=5e-5)  # 32.17 cm ahead of the nose
    assert g.reference_area_m2 == pytest.approx(0.19635, abs=5e-6)
    assert g.reference_length_m == 0.5


def test_cone_half_angle_solves_length_equation():
    th = cone_half_angle(0.05, 0.25, 1.52)
    length = 0.25 / math.tan(th) - 0.05 * (1 / math.sin(th) - 1)
    assert length == pytest.approx(1.52, abs=1e-12)
    # Sharp-cone limit r_n -> 0: tan(th) = R_b / L.
    assert cone_half_angle(1e-12, 0.25, 1.52) == pytest.approx(math.atan(0.25 / 1.52), abs=1e-10)


def test_example_settings(raw):
    case = load_geometry(EXAMPLE)
    assert case.moment_station_m == 0.91
    assert case.knudsen_length_m == 0.5
    assert case.flow.wall_temperature_K == 300.0
    assert case.flow.accommodation_normal == case.flow.accommodation_tangential == 1.0
    assert case.flow.speed_ratio == pytest.approx(7000 / math.sqrt(2 * 321 * 382.6), rel=1e-12)
    assert len(case.table.alpha_deg()) == 181
    assert case.table.log10_knudsen()[[0, -1]].tolist() == [-4.0, 2.0]


def _message(data, source="example.yaml"):
    return refusal(parse_geometry, data, source)


def test_bad_value_names_file_key_and_value(raw):
    data = copy.deepcopy(raw)
    data["geometry"]["base_radius_m"] = -0.25
    assert _message(data) == "example.yaml: geometry.base_radius_m: -0.25 must be > 0"


def test_all_problems_reported_at_once(raw):
    data = copy.deepcopy(raw)
    data["geometry"]["nose_radius_m"] = 0.3          # >= base radius
    data["flow"]["accommodation_normal"] = 1.5
    data["flow"]["wall_temperature_K"] = "hot"
    data["table"]["alpha_step_deg"] = 7.0            # does not divide 180
    data["mesh"]["azimuth_panels"] = 33              # odd
    data["mesh"]["cone_rings"] = 2.5                 # not an integer
    del data["reference"]["knudsen_length_m"]
    data["flow"]["wall_temp"] = 300                  # typo
    assert_names_every_problem(_message(data), (
        "example.yaml: geometry.nose_radius_m: 0.3 must be < geometry.base_radius_m (0.25)",
        "example.yaml: flow.accommodation_normal: 1.5 must be in [0, 1]",
        "example.yaml: flow.wall_temperature_K: 'hot' must be a number",
        "example.yaml: table.alpha_step_deg: 7.0 must divide 180",
        "example.yaml: mesh.azimuth_panels: 33 must be even",
        "example.yaml: mesh.cone_rings: 2.5 must be an integer",
        "example.yaml: reference.knudsen_length_m: missing",
        "example.yaml: flow.wall_temp: unknown key",
    ))


def test_table_must_reach_both_bridge_limits(raw):
    data = copy.deepcopy(raw)
    data["table"]["log10_knudsen_min"] = -2.0
    data["table"]["log10_knudsen_max"] = 0.5
    msg = _message(data)
    assert "table.log10_knudsen_min: -2.0 must be <= -3" in msg
    assert "table.log10_knudsen_max: 0.5 must be >= 1" in msg


def test_moment_station_on_body(raw):
    data = copy.deepcopy(raw)
    data["reference"]["moment_station_m"] = 2.0
    assert "reference.moment_station_m: 2.0 must lie on the body" in _message(data)


def test_boolean_is_not_a_number(raw):
    data = copy.deepcopy(raw)
    data["geometry"]["length_m"] = True
    assert "geometry.length_m: True must be a number, not a boolean" in _message(data)


def test_missing_section_and_not_a_mapping():
    assert "mesh: missing section" in _message({"name": "x", "geometry": {}})
    assert "top level: expected a mapping" in _message([1, 2])

