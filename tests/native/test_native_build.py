"""build/RV6DOF_native.fmu: its modelDescription, binary, packed sources and C core.

The C interpolation, atmosphere and aero lookups are called through ctypes and
compared with the Python core bit for bit (the slopes are computed in C from
the raw table values, with the same algorithms).
"""

import ctypes
import math
import random
import re
import subprocess
import zipfile
from pathlib import Path
from xml.etree import ElementTree

import pytest

from orchestrator.builds.native import CFLAGS, compile_library
from orchestrator.builds.package import validate
from orchestrator.builds.products import NATIVE_VEHICLE, ensure
from orchestrator.builds.toolchains import host_compiler
from orchestrator.io.native_tables import atmosphere_text, convert_aero_database
from orchestrator.paths import ATMOSPHERE_TABLE, DEFAULT_AERO_DATABASE
from rv6dof import earth as python_earth
from rv6dof import interpolation
from rv6dof.aero_database import load_aero_database
from rv6dof.atmosphere import load_atmosphere_table
from rv6dof.bodies import PRESETS
from rv6dof.interface import VARIABLES
from tests.fmi import hosts


def _description(fmu):
    with zipfile.ZipFile(fmu) as archive:
        return ElementTree.fromstring(archive.read("modelDescription.xml"))


def _variables(root):
    return [(v.attrib, [(child.tag, child.attrib) for child in v]) for v in root.iter("ScalarVariable")]


def test_same_variables_as_the_python_fmu_and_own_capabilities(fmu_path, native_fmu_path):
    python, native = _description(fmu_path), _description(native_fmu_path)
    assert _variables(native) == _variables(python)
    assert [v[0]["name"] for v in _variables(native)] == [v.name for v in VARIABLES]   # 54 today
    for tag in ("UnitDefinitions", "LogCategories", "DefaultExperiment", "ModelStructure"):
        assert ElementTree.tostring(native.find(tag)) == ElementTree.tostring(python.find(tag)), tag
    cs = native.find("CoSimulation")
    assert cs.get("modelIdentifier") == NATIVE_VEHICLE.name == native_fmu_path.stem
    assert (cs.get("needsExecutionTool"), cs.get("canGetAndSetFMUstate"), cs.get("canSerializeFMUstate"),
            cs.get("providesDirectionalDerivative")) == ("false", "true", "true", "false")
    with zipfile.ZipFile(native_fmu_path) as archive:
        packed = sorted(Path(n).name for n in archive.namelist() if n.startswith("sources/") and n.endswith(".c"))
        assert f"binaries/linux64/{NATIVE_VEHICLE.name}.so" in archive.namelist()
        assert {"resources/us1976.txt", "resources/example_sphere_cone.txt"} <= set(archive.namelist())
    assert [f.get("name") for f in cs.find("SourceFiles")] == packed


def test_fmpy_validate_and_fmutool_check_are_clean(native_fmu_path):
    assert validate(native_fmu_path) == []
    try:
        fmutool = hosts.fmutool_executable()
    except hosts.HostUnavailable as error:
        pytest.fail(str(error))
    done = subprocess.run([str(fmutool), "-input", str(native_fmu_path), "-check"], capture_output=True,
                          text=True, timeout=300)
    output = re.sub(r"\x1b\[[0-9;]*m", "", done.stdout + done.stderr)
    levels = {line.partition("|")[0].strip() for line in output.splitlines() if "|" in line}
    assert done.returncode == 0 and levels <= {"INFO", "DEBUG"}, output
    assert "No semantic error against the FMI-2 standard." in output


def test_rebuild_only_when_sources_change(native_fmu_path):
    before = native_fmu_path.stat().st_mtime_ns
    assert ensure(NATIVE_VEHICLE, native_fmu_path).rebuilt is False
    assert native_fmu_path.stat().st_mtime_ns == before


def _binary(fmu, folder):
    with zipfile.ZipFile(fmu) as archive:
        path = folder / f"{NATIVE_VEHICLE.name}.so"
        path.write_bytes(archive.read(f"binaries/linux64/{NATIVE_VEHICLE.name}.so"))
    return path


def test_binary_needs_only_libc_and_libm(native_fmu_path, tmp_path):
    binary = _binary(native_fmu_path, tmp_path)
    undefined = subprocess.run(["nm", "-D", "--undefined-only", str(binary)], capture_output=True, text=True,
                               check=True).stdout.split()
    assert not [s for s in undefined if s.startswith(("Py", "_Py", "_Z")) or "GLIBCXX" in s or "CXXABI" in s]
    dynamic = subprocess.run(["readelf", "-d", str(binary)], capture_output=True, text=True, check=True).stdout
    assert sorted(re.findall(r"Shared library: \[(.+?)\]", dynamic)) == ["libc.so.6", "libm.so.6"]
    exported = subprocess.run(["nm", "-D", "--defined-only", str(binary)], capture_output=True, text=True,
                              check=True).stdout
    names = {line.split()[-1] for line in exported.splitlines() if " T " in line}
    assert len(names) == 44 and all(name.startswith("fmi2") for name in names)
    versions = subprocess.run(["objdump", "-T", str(binary)], capture_output=True, text=True, check=True).stdout
    needed = max(tuple(map(int, v.split("."))) for v in re.findall(r"GLIBC_([0-9.]+)", versions))
    assert needed <= (2, 29), needed      # docs/native_fmu.md states the requirement


def test_recompiled_sources_give_the_same_numbers(run_probe, native_fmu_path, native_sources, tmp_path):
    """The packed sources/ rebuilt with the system compiler fly the candidate identically."""
    recompiled = tmp_path / f"{NATIVE_VEHICLE.name}.fmu"
    library = tmp_path / "recompiled.so"
    compile_library(native_sources, library)
    with zipfile.ZipFile(native_fmu_path) as source, zipfile.ZipFile(recompiled, "w") as target:
        for item in source.infolist():
            data = source.read(item.filename)
            if item.filename.startswith("binaries/"):
                data = library.read_bytes()
            target.writestr(item, data)
    light = {"m": 14.9843, "x_cm": -0.125, "Ixx": 0.5996, "I": 6.2341, "q0": 0.02}
    ops = []
    motor = {"propellant_mass": 0.5, "specific_impulse": 220.0, "propellant_station": -0.2, "propellant_k": 0.1,
             "thrust": 400.0}   # burns out at 2.7 s
    for name, parameters in (("flat", light), ("wgs84", {**light, "earth": "wgs84", "latitude0": 0.5,
                                                          "longitude0": -1.0}), ("burn", {**light, **motor})):
        ops += [{"op": "instantiate", "name": name}, {"op": "init", "name": name, "parameters": parameters},
                {"op": "step", "name": name, "count": 300, "size": 0.01}]
    again, packed = run_probe(ops, fmu=recompiled), run_probe(ops, fmu=native_fmu_path)
    burnouts = [[log["message"] for log in report["logs"] if "burnt out" in log["message"]]
                for report in (again, packed)]
    again, packed = again["report"], packed["report"]
    assert again[2] == packed[2] and again[5] == packed[5] and again[8] == packed[8]
    assert again[2]["statuses"] == again[5]["statuses"] == again[8]["statuses"] == [0] * 300
    assert again[2] != again[5] and again[2] != again[8]
    assert burnouts[0] == burnouts[1] and len(burnouts[0]) == 1


# ---- the C core through ctypes -----------------------------------------------------------

class _Allocator(ctypes.Structure):
    _fields_ = [("allocate", ctypes.c_void_p), ("release", ctypes.c_void_p)]


@pytest.fixture(scope="module")
def core(native_sources, tmp_path_factory):
    """The model files of the native FMU as one shared library with every function visible."""
    work = tmp_path_factory.mktemp("core")
    library = work / "core.so"
    files = [str(native_sources / f"{name}.c") for name in
             ("interpolation", "atmosphere", "aero_database", "table_file", "text", "earth")]
    flags = [f for f in CFLAGS if f != "-fvisibility=hidden"] + ["-DRV_EXPORT_INTERNALS"]
    done = subprocess.run([*host_compiler(), *flags, "-shared", "-I", str(native_sources), *files, "-o",
                           str(library), "-lm"], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    lib = ctypes.CDLL(str(library))
    libc = ctypes.CDLL(None)
    allocator = _Allocator(ctypes.cast(libc.calloc, ctypes.c_void_p), ctypes.cast(libc.free, ctypes.c_void_p))
    return lib, allocator, work


def _doubles(values):
    return (ctypes.c_double * len(values))(*values)


def _samples(seed, n):
    rng = random.Random(seed)
    shapes = [[rng.uniform(-1, 1) for _ in range(rng.randint(3, 12))] for _ in range(n)]
    shapes += [[1.0, 2.0], [3.0, -1.0], [0.0, 0.0, 0.0], [1.0, 1.0, 5.0, 5.0, 2.0], [0.0, 1e-300, 2.0, -3.0]]
    return shapes


def test_pchip_slopes_and_cubic_segments_equal_the_python_core(core):
    lib = core[0]
    for values in _samples(1, 300):
        n = len(values)
        slopes = (ctypes.c_double * n)()
        lib.rv_pchip_slopes(_doubles(values), ctypes.c_size_t(n), ctypes.c_size_t(1), slopes)
        assert list(slopes) == interpolation.pchip_slopes(values)
        segments = (ctypes.c_double * (4 * (n - 1)))()
        lib.rv_cubic_segments(_doubles(values), ctypes.c_size_t(n), (ctypes.c_double * n)(), segments)
        assert list(segments) == [c for segment in interpolation.cubic_segments(values) for c in segment]


def test_grid_coordinate_and_hermite_equal_the_python_core(core):
    lib = core[0]
    lib.rv_grid_coordinate.argtypes = [ctypes.c_double, ctypes.c_double, ctypes.POINTER(ctypes.c_size_t),
                                    ctypes.POINTER(ctypes.c_double)]
    lib.rv_hermite_weights.argtypes = [ctypes.c_double, ctypes.POINTER(ctypes.c_double)]
    rng = random.Random(2)
    xs = [rng.uniform(-3, 40) for _ in range(500)] + [math.nan, math.inf, -math.inf, 0.0, 36.0, 35.999999]
    for x in xs:
        i, t = ctypes.c_size_t(), ctypes.c_double()
        lib.rv_grid_coordinate(x, 36.0, ctypes.byref(i), ctypes.byref(t))
        assert (i.value, t.value) == interpolation.grid_coordinate(x, 36.0)
        weights = (ctypes.c_double * 4)()
        tt = min(max(x / 40.0, 0.0), 1.0) if math.isfinite(x) else 0.5
        lib.rv_hermite_weights(tt, weights)
        assert tuple(weights) == interpolation.hermite_weights(tt)
    for rows, cols in ((2, 5), (3, 3), (7, 11)):
        grid = [[rng.uniform(-2, 2) for _ in range(cols)] for _ in range(rows)]
        nodes = (ctypes.c_double * (4 * rows * cols))()
        lib.rv_hermite_nodes(_doubles([v for row in grid for v in row]), ctypes.c_size_t(rows),
                          ctypes.c_size_t(cols), nodes, (ctypes.c_double * (rows + cols))())
        assert list(nodes) == [c for node in interpolation.hermite_nodes(grid) for c in node]


class _Atmosphere(ctypes.Structure):
    """AtmosphereTable of fmu_src/native/atmosphere.h, field for field (the loader writes all of it)."""
    _fields_ = [("rows", ctypes.c_size_t), ("h0", ctypes.c_double), ("dh", ctypes.c_double),
                ("top", ctypes.c_double), ("content", ctypes.c_ulonglong), ("at_coef", ctypes.c_void_p),
                ("eom_coef", ctypes.c_void_p)]


class _Aero(ctypes.Structure):
    """AeroTable of fmu_src/native/aero_database.h, field for field (the loader writes all of it)."""
    _fields_ = [(name, ctypes.c_double) for name in (
        "area", "ref_length", "moment_station", "knudsen_length", "vehicle_length", "alpha0_deg",
        "dalpha_deg", "log_kn0", "dlog_kn")] + [("n_alpha", ctypes.c_size_t), ("n_kn", ctypes.c_size_t),
                                                 ("alpha_top", ctypes.c_double), ("kn_top", ctypes.c_double),
                                                 ("content", ctypes.c_ulonglong), ("nodes", ctypes.c_void_p)]


def _load(lib, allocator, loader, path, table):
    not_found, error = ctypes.c_int(), ctypes.create_string_buffer(1024)
    status = getattr(lib, loader)(str(path).encode(), ctypes.byref(allocator), ctypes.byref(table),
                                  ctypes.byref(not_found), error, ctypes.c_size_t(1024))
    assert status == 0, error.value.decode()


LAYOUTS = {"AtmosphereTable": ("atmosphere.h", "_Atmosphere"), "AeroTable": ("aero_database.h", "_Aero")}


def test_the_ctypes_mirrors_have_the_c_layouts(native_sources, tmp_path):
    """Each ctypes structure these tests hand to the C loaders has the C struct's size and field
    offsets. Once `content` was added in C alone: the loaders wrote past the Python buffer, and the
    test process crashed later in its garbage collector (PYTHONMALLOC=debug: bad trailing pad byte)."""
    lines = ['#include <stdio.h>', '#include <stddef.h>', *(f'#include "{h}"' for h, _m in LAYOUTS.values()),
             'int main(void) {']
    for struct, (_header, mirror) in LAYOUTS.items():
        lines.append(f'    printf("{struct} size %zu\\n", sizeof({struct}));')
        for name, _type in globals()[mirror]._fields_:
            lines.append(f'    printf("{struct} {name} %zu\\n", offsetof({struct}, {name}));')
    source = tmp_path / "layouts.c"
    source.write_text("\n".join([*lines, "    return 0;", "}"]) + "\n")
    program = tmp_path / "layouts"
    built = subprocess.run([*host_compiler(), "-I", str(native_sources), str(source), "-o", str(program)],
                           capture_output=True, text=True, timeout=120)
    assert built.returncode == 0, built.stderr
    printed = dict(line.rsplit(" ", 1) for line in subprocess.run(
        [str(program)], capture_output=True, text=True, timeout=60, check=True).stdout.splitlines())
    for struct, (_header, mirror) in LAYOUTS.items():
        cls = globals()[mirror]
        assert int(printed[f"{struct} size"]) == ctypes.sizeof(cls), struct
        for name, _type in cls._fields_:
            assert int(printed[f"{struct} {name}"]) == getattr(cls, name).offset, (struct, name)


def test_atmosphere_lookups_equal_the_python_core(core):
    lib, allocator, work = core
    python = load_atmosphere_table(ATMOSPHERE_TABLE)
    path = work / "us1976.txt"
    path.write_text(atmosphere_text(python, ATMOSPHERE_TABLE.name))
    table = _Atmosphere()
    _load(lib, allocator, "rv_load_atmosphere_table", path, table)
    lib.rv_atmosphere_at.argtypes = [ctypes.POINTER(_Atmosphere), ctypes.c_double, ctypes.POINTER(ctypes.c_double)]
    lib.rv_density_and_log10_mean_free_path.argtypes = [ctypes.POINTER(_Atmosphere), ctypes.c_double,
                                                     ctypes.POINTER(ctypes.c_double), ctypes.POINTER(ctypes.c_double)]
    rng = random.Random(3)
    for h in [rng.uniform(-1e3, 1.1e6) for _ in range(3000)] + [0.0, 1e6, math.nan, 250.0, 121920.0]:
        out = (ctypes.c_double * 4)()
        lib.rv_atmosphere_at(ctypes.byref(table), h, out)
        assert tuple(out) == python.at(h), h
        rho, log_mfp = ctypes.c_double(), ctypes.c_double()
        lib.rv_density_and_log10_mean_free_path(ctypes.byref(table), h, ctypes.byref(rho), ctypes.byref(log_mfp))
        assert (rho.value, log_mfp.value) == python.density_and_log10_mean_free_path(h), h
    lib.rv_free_atmosphere_table(ctypes.byref(table), ctypes.byref(allocator))


def test_aero_coefficients_equal_the_python_core(core):
    lib, allocator, work = core
    python = load_aero_database(DEFAULT_AERO_DATABASE)
    path = convert_aero_database(DEFAULT_AERO_DATABASE, work / "example.txt")
    table = _Aero()
    _load(lib, allocator, "rv_load_aero_database", path, table)
    lib.rv_aero_coefficients.argtypes = [ctypes.POINTER(_Aero), ctypes.c_double, ctypes.c_double,
                                      ctypes.POINTER(ctypes.c_double)]
    rng = random.Random(4)
    points = [(rng.uniform(-0.1, 3.3), rng.uniform(-5.0, 3.0)) for _ in range(3000)]
    points += [(0.0, -4.0), (math.pi, 2.0), (math.nan, math.inf), (1e-9, -math.inf), (0.5, math.nan)]
    for alpha, log_kn in points:
        out = (ctypes.c_double * 6)()
        lib.rv_aero_coefficients(ctypes.byref(table), alpha, log_kn, out)
        assert tuple(out) == python.coefficients(alpha, log_kn), (alpha, log_kn)
    lib.rv_free_aero_database(ctypes.byref(table), ctypes.byref(allocator))


class _RoundEarth(ctypes.Structure):
    _fields_ = [("kind", ctypes.c_int)] + [(name, ctypes.c_double) for name in ("a", "e2", "gm", "j2", "omega")] + [
        ("k", ctypes.c_double * 3), ("centre", ctypes.c_double * 3), ("i0_to_eci", (ctypes.c_double * 3) * 3)]


def _vector(values):
    return tuple(values)


def _earth_points(earth, rng):
    """Points (rho from the centre) over the globe and in space, on the axis, and in the Earth's core."""
    k = earth.k
    points = []
    for _ in range(400):
        direction = [rng.gauss(0, 1) for _ in range(3)]
        n = math.sqrt(sum(c * c for c in direction))
        radius = earth.a + rng.choice([rng.uniform(-2e4, 2e5), rng.uniform(0, 1e8), rng.uniform(-6e6, 0)])
        points.append(tuple(radius / n * c for c in direction))
    points += [tuple(s * earth.a * c for c in k) for s in (1.0, -1.001)]      # the poles: east undefined
    points += [tuple(1e3 * c for c in k), (1.0, 2.0, 3.0)]                    # near the centre
    return points


@pytest.mark.parametrize("kind, latitude0, longitude0, g0", [
    ("spherical", 0.3, 2.0, 9.80665), ("wgs84", 0.5, -1.0, 9.80665), ("wgs84", -1.5707963267948966, 6.0, 1.0),
    ("wgs84", 0.0, 0.0, 9.80665), ("spherical", 1.2, -5.5, 3.7), ("mars", 0.4, 2.0, 9.80665),
    ("mars", -1.5707963267948966, -3.0, 9.80665), ("nesc_sphere", -0.7, 1.0, 9.80665)])
def test_round_earth_functions_equal_the_python_core(core, kind, latitude0, longitude0, g0):
    """earth.c against rv6dof.earth, function for function, bit for bit (where Python raises, C says so)."""
    lib = core[0]
    earth = python_earth.round_earth(kind, latitude0, longitude0, g0)
    c_earth = _RoundEarth()
    body = PRESETS.get(kind)
    constants = (ctypes.c_double * 5)(*((body.a, body.flattening, body.gm, body.j2, body.omega) if body else ()))
    lib.rv_round_earth.argtypes = [ctypes.POINTER(_RoundEarth), ctypes.c_int, ctypes.c_double * 5] + \
        [ctypes.c_double] * 3
    lib.rv_round_earth(ctypes.byref(c_earth), 1 if kind == "spherical" else 2, constants, latitude0, longitude0, g0)
    assert (c_earth.a, c_earth.e2, c_earth.gm, c_earth.j2, c_earth.omega) == (
        earth.a, earth.e2, earth.gm, earth.j2, earth.omega)
    assert (_vector(c_earth.k), _vector(c_earth.centre)) == (earth.k, earth.centre)
    assert tuple(_vector(row) for row in c_earth.i0_to_eci) == earth.i0_to_eci
    lib.rv_earth_b.restype = ctypes.c_double
    assert lib.rv_earth_b(ctypes.byref(c_earth)) == earth.b
    lib.rv_longitude.restype = ctypes.c_double
    lib.rv_longitude.argtypes = [ctypes.POINTER(_RoundEarth), ctypes.POINTER(ctypes.c_double), ctypes.c_double]
    lib.rv_geodetic.argtypes = [ctypes.POINTER(_RoundEarth), ctypes.POINTER(ctypes.c_double),
                             ctypes.POINTER(ctypes.c_double), ctypes.POINTER(ctypes.c_double)]
    rng = random.Random(5)
    raised = []
    for rho in _earth_points(earth, rng):
        c_rho = _doubles(rho)
        out = (ctypes.c_double * 3)()
        assert lib.rv_gravitation(ctypes.byref(c_earth), c_rho, out) == 0
        assert tuple(out) == python_earth.gravitation(earth, rho)
        velocity = tuple(rng.uniform(-8e3, 8e3) for _ in range(3))
        lib.rv_air_velocity(ctypes.byref(c_earth), c_rho, _doubles(velocity), out)
        assert tuple(out) == python_earth.air_velocity(earth, rho, velocity)
        latitude, altitude = ctypes.c_double(), ctypes.c_double()
        status = lib.rv_geodetic(ctypes.byref(c_earth), c_rho, ctypes.byref(latitude), ctypes.byref(altitude))
        try:
            expected = python_earth.geodetic(earth, rho)
        except (ArithmeticError, ValueError) as error:
            raised.append(math.sqrt(sum(c * c for c in rho)))
            assert status == {"math domain error": -1, "float division by zero": -2}[str(error)], rho
            continue
        assert status == 0 and (latitude.value, altitude.value) == expected, rho
        t = rng.uniform(0.0, 1e4)
        assert lib.rv_longitude(ctypes.byref(c_earth), c_rho, t) == python_earth.longitude(earth, rho, t)
        north, east, down = (ctypes.c_double * 3)(), (ctypes.c_double * 3)(), (ctypes.c_double * 3)()
        lib.rv_local_north_east_down(ctypes.byref(c_earth), c_rho, ctypes.c_double(latitude.value), north, east, down)
        assert (tuple(north), tuple(east), tuple(down)) == python_earth.local_north_east_down(earth, rho,
                                                                                              latitude.value)
    # only an ellipsoid's closed form fails, and only within a e^2 (~43 km on Earth) of the centre
    assert (raised == []) if earth.e2 == 0.0 else (len(raised) >= 1 and max(raised) < earth.a * earth.e2), raised
