"""environment.body: a preset by name, a preset changed, or a new sphere or ellipsoid."""

import shutil

import pytest
import yaml

from orchestrator.cli import main
from orchestrator.config.scenario import load_scenario
from orchestrator.paths import ATMOSPHERE_TABLE
from rv6dof.bodies import MARS, NESC_SPHERE

from .test_scenario import EXAMPLE, _copy_models, _write


def _scenario(tmp_path, environment):
    data = yaml.safe_load(EXAMPLE.read_text())
    data["environment"] = {k: v for k, v in {**data["environment"], **environment}.items() if v is not None}
    return _write(_copy_models(tmp_path), data)


def test_a_preset_name_is_the_fmu_earth_value(tmp_path):
    target = load_scenario(_scenario(tmp_path, {"body": "mars"})).fmu_parameters("target")
    assert target["earth"] == "mars"
    assert not any(name.startswith("body_") for name in target)


def test_the_older_earth_key_still_works(tmp_path):
    assert load_scenario(_scenario(tmp_path, {"earth": "wgs84"})).fmu_parameters("target")["earth"] == "wgs84"


def test_a_changed_preset_gives_the_body_parameters(tmp_path):
    """NESC case 4: the check-case sphere without rotation."""
    target = load_scenario(_scenario(tmp_path, {"body": {"preset": "nesc_sphere", "rotation_rate_rad_s": 0.0}})
                           ).fmu_parameters("target")
    assert target["earth"] == "sphere"
    assert (target["body_radius"], target["body_gm"], target["body_rotation_rate"]) == (
        NESC_SPHERE.a, NESC_SPHERE.gm, 0.0)


def test_a_new_ellipsoid(tmp_path):
    body = {"shape": "ellipsoid", "radius_m": MARS.a, "flattening": MARS.flattening, "gm_m3_s2": MARS.gm,
            "j2": MARS.j2, "rotation_rate_rad_s": MARS.omega}
    target = load_scenario(_scenario(tmp_path, {"body": body})).fmu_parameters("target")
    assert target["earth"] == "ellipsoid"
    assert [target[f"body_{k}"] for k in ("radius", "flattening", "gm", "j2", "rotation_rate")] == [
        MARS.a, MARS.flattening, MARS.gm, MARS.j2, MARS.omega]


@pytest.mark.parametrize("environment, expected", [
    ({"body": "Mars"}, "environment.body: 'Mars' must be one of flat, spherical, wgs84, nesc_sphere, mars"),
    ({"body": "mars", "earth": "wgs84"}, "environment.body: give body or earth, not both"),
    ({"body": {"radius_m": 1.0e6, "gm_m3_s2": 1.0e13}}, "environment.body.shape: missing"),
    ({"body": {"shape": "sphere", "gm_m3_s2": 1.0e13}}, "environment.body.radius_m: missing"),
    ({"body": {"shape": "sphere", "radius_m": 1.0e6, "gm_m3_s2": 1.0e13, "j2": 0.001}},
     "environment.body.j2: 0.001: a sphere has none"),
    ({"body": {"preset": "mars", "flattening": 0.7}}, "environment.body.flattening: 0.7 must be <= 0.5"),
    ({"body": {"preset": "pluto"}}, "environment.body.preset: 'pluto' must be one of wgs84, nesc_sphere, mars"),
    ({"body": {"shape": "torus"}}, "environment.body.shape: 'torus' must be one of sphere, ellipsoid"),
    ({"body": {"preset": "mars", "radius": 3.0e6}}, "environment.body.radius: unknown key"),
])
def test_a_bad_body_exits_2_naming_the_key(tmp_path, capsys, environment, expected):
    assert main(["similarity", str(_scenario(tmp_path, environment))]) == 2
    err = capsys.readouterr().err
    assert expected in err
    assert "None" not in err and "Traceback" not in err


def test_the_atmosphere_key_is_a_file_relative_to_the_scenario(tmp_path):
    path = _scenario(tmp_path, {"atmosphere": "air.csv"})
    shutil.copyfile(ATMOSPHERE_TABLE, path.parent / "air.csv")        # read (checked) at load too
    assert load_scenario(path).fmu_parameters("target")["atmosphere"] == str(path.parent / "air.csv")


def test_a_missing_atmosphere_file_exits_2(tmp_path, capsys):
    assert main(["similarity", str(_scenario(tmp_path, {"atmosphere": "none.csv"}))]) == 2
    assert "environment.atmosphere: 'none.csv': file" in capsys.readouterr().err
