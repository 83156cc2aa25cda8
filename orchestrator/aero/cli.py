"""`trajmatch aero generate`, `aero plot` and `aero convert` (argparse front end).

The main CLI calls `add_parser(subparsers)` and dispatches `args.func(args)`;
each command returns 0 on success and 2 on bad input, with a one-line
message on stderr (no traceback).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..paths import ATMOSPHERE_TABLE as DEFAULT_ATMOSPHERE
from .errors import AeroInputError


def _fail(command: str, message: str) -> int:
    print(f"trajmatch aero {command}: error: {' '.join(message.split())}", file=sys.stderr)
    return 2


def run_generate(args: argparse.Namespace) -> int:
    """Read GEOMETRY.yaml, write DATABASE.json."""
    from ..progress import Silent, Tracker, sink_for
    from .database import generate_database, write_database
    from .geometry import load_geometry

    quiet = getattr(args, "quiet", False)       # -q (orchestrator.cli's verbosity options)
    progress = Tracker("aero generate", None, Silent() if quiet else sink_for(True, sys.stderr, "table"))

    def on_progress(done: int, total: int, what: str) -> None:
        progress.total = total
        progress.update(done, detail=f"load table {done}/{total} ({what})")

    try:
        case = load_geometry(args.geometry)
        db = generate_database(case, on_progress)
        progress.close()
        path = write_database(db, args.output)
    except AeroInputError as exc:
        return _fail("generate", str(exc))
    except OSError as exc:
        return _fail("generate", f"{args.output}: cannot write: {exc.strerror or exc}")
    finally:
        progress.close()
    shape = (len(db["axes"]["log10_knudsen"]), len(db["axes"]["alpha_total_deg"]))
    print(f"wrote {path} ({shape[0]} log10 Kn x {shape[1]} alpha, "
          f"{path.stat().st_size / 1e6:.2f} MB)")
    return 0


def run_plot(args: argparse.Namespace) -> int:
    """Read DATABASE.json, draw coefficients against altitude into PNG."""
    from .database import load_database_checked
    from .plot import plot_profile
    from .profile import altitude_profile

    try:
        db = load_database_checked(args.database)
    except AeroInputError as exc:
        return _fail("plot", str(exc))
    try:
        from rv6dof.atmosphere import load_atmosphere_table
        atmosphere = load_atmosphere_table(args.atmosphere)
    except (ImportError, OSError, ValueError) as exc:
        return _fail("plot", f"{args.atmosphere}: cannot load the atmosphere table: {exc}")
    try:
        path = plot_profile(altitude_profile(db, atmosphere), args.output)
    except OSError as exc:
        return _fail("plot", f"{args.output}: cannot write: {exc.strerror or exc}")
    print(f"wrote {path}")
    return 0


def run_convert(args: argparse.Namespace) -> int:
    """Check DATABASE.json, write the converted form the native FMU reads."""
    from rv6dof.aero_database import AeroDatabaseError

    from ..io.native_tables import convert_aero_database

    try:
        path = convert_aero_database(Path(args.database), Path(args.output))
    except AeroDatabaseError as exc:
        return _fail("convert", str(exc))
    except OSError as exc:
        return _fail("convert", f"{args.output}: cannot write: {exc.strerror or exc}")
    print(f"wrote {path}")
    return 0


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register `aero generate`, `aero plot` and `aero convert` on an argparse subparsers object."""
    aero = subparsers.add_parser(
        "aero", help="sphere-cone aerodynamic database (generate, plot, convert)",
        description="Aerodynamic database for sphere-cones across free-molecular, "
                    "transitional and continuum flow (docs/aero_database.md).")
    commands = aero.add_subparsers(dest="aero_command", metavar="{generate,plot,convert}", required=True)

    _command(commands, "generate", run_generate, "geometry YAML -> database JSON",
             "Compute a trajmatch-aero database from a geometry file.",
             ("geometry", "GEOMETRY.yaml", "geometry and flow settings"), "DATABASE.json")
    plot = _command(commands, "plot", run_plot, "database JSON -> PNG against altitude",
                    "Plot C_A(0), C_N slope, x_cp, C_mq, C_lp against altitude over 245,000-400,000 ft.",
                    ("database", "DATABASE.json", None), "PNG")
    plot.add_argument("--atmosphere", type=Path, default=DEFAULT_ATMOSPHERE, metavar="CSV",
                      help="US 1976 atmosphere table (default: models/atmosphere/us1976.csv)")
    _command(commands, "convert", run_convert, "database JSON -> the text form the native FMU reads",
             "Check a database and write it for RV6DOF_native.fmu (docs/native_fmu.md, 'Resources').",
             ("database", "DATABASE.json", None), "DATABASE.txt")
    return aero


def _command(commands, name: str, func, summary: str, description: str, source: tuple[str, str, str | None],
             output: str) -> argparse.ArgumentParser:
    """One aero command: its input file (name, metavar, help) and -o OUTPUT, run by func."""
    parser = commands.add_parser(name, help=summary, description=description)
    parser.add_argument(source[0], metavar=source[1], help=source[2])
    parser.add_argument("-o", "--output", required=True, metavar=output)
    parser.set_defaults(func=func)
    return parser
