"""`aero generate` / `aero plot`: exit codes and one-line messages."""

import argparse
import json
from pathlib import Path

import pytest
import yaml

from orchestrator.aero import cli

REPO = Path(__file__).resolve().parents[2]
GEOMETRY = REPO / "models" / "aero" / "example_geometry.yaml"
SHIPPED = REPO / "models" / "aero" / "example_sphere_cone.json"


def run(*argv):
    parser = argparse.ArgumentParser(prog="trajmatch")
    cli.add_parser(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args([str(a) for a in argv])
    return args.func(args)


@pytest.fixture
def small_geometry(tmp_path):
    data = yaml.safe_load(GEOMETRY.read_text(encoding="utf-8"))
    data["mesh"] = {"cap_rings": 4, "cone_rings": 12, "base_rings": 4, "azimuth_panels": 16}
    data["table"] = {"alpha_step_deg": 15.0, "log10_knudsen_min": -3.0,
                     "log10_knudsen_max": 1.0, "log10_knudsen_step": 1.0}
    path = tmp_path / "small.yaml"
    path.write_text(yaml.safe_dump(data), encoding="utf-8")
    return path, data


def test_generate_then_plot(small_geometry, tmp_path, capsys):
    geometry, _ = small_geometry
    out = tmp_path / "out" / "db.json"
    assert run("aero", "generate", geometry, "-o", out) == 0
    db = json.loads(out.read_text(encoding="utf-8"))
    assert len(db["axes"]["alpha_total_deg"]) == 13 and len(db["axes"]["log10_knudsen"]) == 5
    png = tmp_path / "db.png"
    assert run("aero", "plot", out, "-o", png) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    err = capsys.readouterr().err          # generate's progress lines only (tests/cli/test_progress.py)
    assert all(line.startswith("aero generate: load table ") for line in err.splitlines()), err


def test_generate_bad_geometry(small_geometry, tmp_path, capsys):
    path, data = small_geometry
    data["geometry"]["base_radius_m"] = -0.25
    data["flow"]["gamma"] = 0.9
    path.write_text(yaml.safe_dump(data), encoding="utf-8")
    out = tmp_path / "never.json"
    assert run("aero", "generate", path, "-o", out) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert f"{path}: geometry.base_radius_m: -0.25 must be > 0" in err
    assert f"{path}: flow.gamma: 0.9 must be in (1, 5/3]" in err
    assert not out.exists()


def test_generate_missing_file(tmp_path, capsys):
    assert run("aero", "generate", tmp_path / "nope.yaml", "-o", tmp_path / "x.json") == 2
    err = capsys.readouterr().err
    assert "nope.yaml: cannot read" in err and err.count("\n") == 1


def test_plot_malformed_database(tmp_path, capsys):
    data = json.loads(SHIPPED.read_text(encoding="utf-8"))
    del data["reference"]["knudsen_length_m"]
    data["coefficients"]["C_N"][0] = [0.0]
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(data), encoding="utf-8")
    assert run("aero", "plot", bad, "-o", tmp_path / "bad.png") == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert f"{bad}: reference.knudsen_length_m: missing" in err
    assert f"{bad}: coefficients.C_N[0]: has 1 entries, expected 181" in err
    assert not (tmp_path / "bad.png").exists()


def test_plot_missing_atmosphere(tmp_path, capsys):
    code = run("aero", "plot", SHIPPED, "-o", tmp_path / "x.png",
               "--atmosphere", tmp_path / "none.csv")
    assert code == 2
    assert "none.csv: cannot load the atmosphere table" in capsys.readouterr().err


def test_subcommand_required():
    with pytest.raises(SystemExit) as info:
        run("aero")
    assert info.value.code == 2
