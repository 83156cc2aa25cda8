"""`trajmatch build` builds both FMUs; `trajmatch aero convert` checks and converts a database."""

import argparse
import json

from orchestrator import cli as main_cli
from orchestrator.aero import cli
from orchestrator.io.native_tables import aero_database_text
from orchestrator.paths import DEFAULT_AERO_DATABASE
from rv6dof.aero_database import load_aero_database


def run(*argv):
    parser = argparse.ArgumentParser(prog="trajmatch")
    cli.add_parser(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args([str(a) for a in argv])
    return args.func(args)


def test_convert_writes_the_checked_database_exactly(tmp_path, capsys):
    out = tmp_path / "db.txt"
    assert run("aero", "convert", DEFAULT_AERO_DATABASE, "-o", out) == 0
    assert capsys.readouterr().out.strip() == f"wrote {out}"
    text = out.read_text()
    assert text == aero_database_text(load_aero_database(DEFAULT_AERO_DATABASE), DEFAULT_AERO_DATABASE.name)
    numbers = [float(v) for line in text.splitlines()
               if line and not line.startswith(("#", "trajmatch", "coefficients", "geometry", "reference", "axes"))
               for v in line.split()]
    grids = load_aero_database(DEFAULT_AERO_DATABASE).grids
    assert numbers == [v for grid in grids for row in grid for v in row]    # exact round trip


def test_convert_refuses_a_bad_database_naming_every_problem(tmp_path, capsys):
    data = json.loads(DEFAULT_AERO_DATABASE.read_text())
    del data["reference"]["area_m2"]
    data["coefficients"]["C_lp"][0][0] = 0.5
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(data))
    assert run("aero", "convert", bad, "-o", tmp_path / "bad.txt") == 2
    error = capsys.readouterr().err
    assert "reference.area_m2: missing" in error and "C_lp[0][0]: 0.5 must be <= 0" in error
    assert not (tmp_path / "bad.txt").exists()


def test_build_builds_both_fmus(native_fmu_path, fmu_path, loop_library, capsys):
    from orchestrator.builds.products import NATIVE3_VEHICLE, NATIVE_THRUST_LAW, NATIVE_VEHICLE, ensure

    native, native3, law_native = ensure(NATIVE_VEHICLE, native_fmu_path), ensure(NATIVE3_VEHICLE), \
        ensure(NATIVE_THRUST_LAW)
    assert main_cli.main(["build"]) == 0
    lines = capsys.readouterr().out.splitlines()
    law = fmu_path.with_name("ThrustLaw.fmu")   # the thrust-law FMUs and the master's loop alongside
    assert lines == [f"up to date: {fmu_path}", f"up to date: {native_fmu_path}", f"  {native.summary()}",
                     f"up to date: {native3.path}", f"  {native3.summary()}", f"up to date: {law}",
                     f"up to date: {law_native.path}", f"  {law_native.summary()}",
                     f"up to date: {loop_library}"]
    assert lines[2].startswith("  RV6DOF_native.fmu: binaries for linux64")
