"""What `trajmatch build` makes, declared as data, and the one way to make it: `ensure`.

Five FMUs and the stepping library, each a Product: its file under build/,
the kind of build (pythonfmu, native C for FMI 2 or 3, the loop library),
its model (the Python slave and its table; the C model's folder) and the
inputs its content hash is over. `ensure(product)` rebuilds a product only
when that hash (orchestrator.builds.package.content_hash, over the inputs and
the tools' versions) differs from the one its file holds.
"""

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from ..paths import (
    ATMOSPHERE_TABLE,
    BUILD,
    DEFAULT_AERO_DATABASE,
    NATIVE3_FMU,
    NATIVE_FMU,
    PACKAGE,
    PROJECT_ROOT,
    PYTHON_FMU,
    THRUST_LAW_FMU,
    THRUST_LAW_NATIVE_FMU,
)
from .package import BuildError, BuildResult, content_hash, up_to_date

FMU_SOURCES = PROJECT_ROOT / "fmu_src"
PHYSICS_PACKAGE = FMU_SOURCES / "rv6dof"
BUILD_CODE = Path(__file__).resolve().parent
VERSION_FILE = PACKAGE / "__init__.py"
"""Where the version every FMU's modelDescription states (__version__) is written: a build input."""
PYTHON, NATIVE, LOOP = "pythonfmu", "native", "loop"


def _vehicle_variables():
    from rv6dof.interface import VARIABLES

    return VARIABLES


def _thrust_law_variables():
    from rv6dof.thrust_law import VARIABLES

    return VARIABLES


@dataclass(frozen=True)
class Product:
    """One file `trajmatch build` makes."""

    name: str
    """The file's stem: an FMU's modelIdentifier (its file name must be <name>.fmu)."""
    path: Path
    """Where it is built by default."""
    kind: str
    """PYTHON (pythonfmu), NATIVE (compiled C, every platform with a compiler) or LOOP."""
    fmi: int = 2
    script: Path | None = None
    """The Python slave: a pythonfmu FMU's script, a native twin's attributes (author, ...)."""
    slave_class: str = ""
    variables: Callable[[], tuple] = field(default=_vehicle_variables, compare=False)
    """The slave's variable table (rv6dof.interface.VARIABLES, rv6dof.thrust_law.VARIABLES)."""
    model: str = ""
    """A native FMU's C model: its folder in fmu_src/native/ (rv6dof, thrust_law)."""
    vehicle: bool = True
    """Whether it flies the vehicle: it packs the atmosphere and an aero database."""


VEHICLE = Product("RV6DOF", PYTHON_FMU, PYTHON, script=FMU_SOURCES / "RV6DOF.py", slave_class="RV6DOF")
THRUST_LAW = Product("ThrustLaw", THRUST_LAW_FMU, PYTHON, script=FMU_SOURCES / "ThrustLaw.py",
                     slave_class="ThrustLaw", variables=_thrust_law_variables, vehicle=False)
NATIVE_VEHICLE = Product("RV6DOF_native", NATIVE_FMU, NATIVE, 2, VEHICLE.script, "RV6DOF", model="rv6dof")
NATIVE3_VEHICLE = Product("RV6DOF_native3", NATIVE3_FMU, NATIVE, 3, VEHICLE.script, "RV6DOF", model="rv6dof")
NATIVE_THRUST_LAW = Product("ThrustLaw_native", THRUST_LAW_NATIVE_FMU, NATIVE, 2, THRUST_LAW.script, "ThrustLaw",
                            _thrust_law_variables, "thrust_law", vehicle=False)
STEPPER = Product("trajmatch_stepper", BUILD / "trajmatch_stepper.so", LOOP, vehicle=False)
PRODUCTS = (VEHICLE, NATIVE_VEHICLE, NATIVE3_VEHICLE, THRUST_LAW, NATIVE_THRUST_LAW, STEPPER)
"""In the order `trajmatch build` makes them."""
BY_PATH = {product.path.resolve(): product for product in PRODUCTS}


def inputs(product: Product, aero_database: Path = DEFAULT_AERO_DATABASE) -> list[Path]:
    """The files `product` is made of: its content hash is over these."""
    if product.kind == LOOP:
        from .loop import LOOP_SOURCE, loop_headers

        return [LOOP_SOURCE, BUILD_CODE / "loop.py", *loop_headers()]
    files = [*filter(None, [product.script]), VERSION_FILE, *sorted(PHYSICS_PACKAGE.rglob("*.py")),
             *(BUILD_CODE / f"{name}.py" for name in ("products", "package", "model_structure", "pythonfmu"))]
    if product.kind == NATIVE:
        from .native import header_files, source_files

        files += [BUILD_CODE / "native.py", BUILD_CODE / "toolchains.py", PACKAGE / "io" / "native_tables.py",
                  *source_files(product.fmi, product.model), *header_files(product.fmi)]
    if product.vehicle:
        files += [ATMOSPHERE_TABLE, Path(aero_database)]
    return files


def _tools(product: Product) -> str:
    """The tools' part of the hash: their versions and flags (a new compiler rebuilds)."""
    if product.kind == PYTHON:
        import pythonfmu

        return f"pythonfmu {pythonfmu.__version__}\n"
    if product.kind == LOOP:
        from .loop import LOOP_CFLAGS

        return " ".join(LOOP_CFLAGS) + "\n"
    from .native import CFLAGS, targets_of
    from .toolchains import toolchain_signature

    return " ".join(CFLAGS) + "\n" + toolchain_signature(targets_of(product.fmi))


def source_hash(product: Product, aero_database: Path = DEFAULT_AERO_DATABASE) -> str:
    """sha256 over the product's inputs and tools (orchestrator.builds.package.content_hash)."""
    return content_hash(f"{product.name}\n{_tools(product)}", inputs(product, aero_database))


def ensure(product: Product, dest: Path | None = None, *, aero_database: Path = DEFAULT_AERO_DATABASE,
           force: bool = False) -> BuildResult:
    """Build `product` at `dest` (default its path) unless it is up to date with its inputs."""
    dest = Path(dest or product.path)
    if product.kind == NATIVE and dest.stem != product.name:
        raise BuildError(f"{dest}: the file name must be {product.name}.fmu (its modelIdentifier)")
    missing = [path for path in inputs(product, aero_database) if not Path(path).is_file()]
    if missing:
        raise BuildError(f"missing FMU input {missing[0]}")
    wanted = source_hash(product, aero_database)
    if product.kind == LOOP:
        from .loop import build_loop_library, holds_hash

        if not force and holds_hash(dest, wanted):
            return BuildResult(dest, wanted, rebuilt=False)
        build_loop_library(dest, wanted)
        return BuildResult(dest, wanted, rebuilt=True)
    done = up_to_date(dest, wanted, force)
    if done is not None:
        return done
    database = aero_database if product.vehicle else None
    if product.kind == PYTHON and product.script is not None:
        from .pythonfmu import build_python_fmu

        build_python_fmu(product.script, PHYSICS_PACKAGE, dest, wanted, database, product.variables())
        return BuildResult(dest, wanted, rebuilt=True)
    from .native import build_native_fmu

    platforms, left_out = build_native_fmu(product, dest, wanted, database)
    return BuildResult(dest, wanted, True, platforms, left_out)
