"""The native FMUs' binaries for other platforms, cross-compiled by `trajmatch build`.

- win64 / x86_64-windows: a Windows C master (MinGW-w64) loads the FMU's DLL
  under wine and flies the example target trajectory;
- aarch64-linux: an aarch64 master flies it under qemu-user;
- darwin64 / x86_64-darwin / aarch64-darwin: nothing here runs macOS, so the
  dylibs are checked, not run: Mach-O format, CPU, exported FMI functions,
  linked libraries only libSystem.

Each flight must equal the linux64 binary's within 1e-12 of each state's range
over the trajectory (the platforms' libm differ in the last bit of some
functions); which states are bit for bit is printed. A platform whose compiler
or emulator is missing is skipped with the reason (a failure on CI, which
installs them all).
"""

import subprocess

import numpy as np
import pytest

from orchestrator.builds.package import platforms_of, stored_hash, validate
from orchestrator.builds.products import NATIVE_VEHICLE, ensure, source_hash
from orchestrator.builds.toolchains import MACOS_EXTRA, TARGET_BY_NAME, fmi2_targets
from orchestrator.config.scenario import load_scenario
from orchestrator.matching.evaluation import Evaluator
from rv6dof.frames import STATE_NAMES
from tests.conftest import EXAMPLE, in_ci
from tests.native import platforms
from tests.native.binary_formats import MH_DYLIB, pe_exports, read_macho

LINKER_SYMBOLS = {"_mh_dylib_header", "__dso_handle"}
"""Defined by the macOS linker in every dylib (Apple's ld64 as well as zig's)."""
TOLERANCE = 1e-12
"""Of each state's range over the example trajectory: a few ulps of libm, never an algorithm difference."""


def _missing(reason: str):
    """Skip with the reason; on CI, which installs every toolchain, fail."""
    if in_ci():
        pytest.fail(f"cross toolchain missing on CI: {reason}")
    pytest.skip(reason)


def _available(check, *args):
    try:
        return check(*args)
    except platforms.PlatformUnavailable as error:
        _missing(str(error))


def _require(binary, install: str):
    if not binary.is_file():
        _missing(f"the FMU has no {binary.parent.name}/{binary.name} ({install})")
    return binary


@pytest.fixture(scope="module")
def example_target(native_fmu_path):
    """(parameters, steps, step, states) of the example's target, flown by the orchestrator (fmpy, linux64)."""
    scenario = load_scenario(EXAMPLE)
    with Evaluator(scenario, native_fmu_path) as evaluator:
        target, steps = evaluator.target, evaluator.n_steps
    return scenario.fmu_parameters("target"), steps, scenario.experiment.step, target.states


@pytest.fixture(scope="session")
def wine_env(tmp_path_factory):
    """A fresh wine prefix for the session (its first start takes ~15 s)."""
    return {"WINEPREFIX": str(tmp_path_factory.mktemp("wine")), "WINEDEBUG": "-all",
            "WINEDLLOVERRIDES": "mscoree,mshtml="}


@pytest.fixture(scope="session")
def masters(tmp_path_factory):
    """fly_master.c compiled per platform, on demand."""
    folder, built = tmp_path_factory.mktemp("masters"), {}

    def master(platform):
        if platform.target not in built:
            built[platform.target] = platforms.compile_master(platform, folder)
        return built[platform.target]

    return master


def fly_on(platform, fmu, example_target, masters, wine_env):
    """The example target's state trajectory flown by the platform's binary of `fmu`."""
    _available(platforms.runner_command, platform)
    master = _available(masters, platform)
    parameters, steps, step, _ = example_target
    rows = platforms.fly(platform, master, fmu, parameters, STATE_NAMES, steps, step,
                         wine_env if platform.windows else None)
    return rows[:, 1:]


def report(label, flown, reference):
    deviation = platforms.deviations(flown, reference)
    exact = [name for name, d in zip(STATE_NAMES, deviation, strict=True) if d == 0.0]
    others = ", ".join(f"{n} {d:.2g}" for n, d in zip(STATE_NAMES, deviation, strict=True) if d)
    print(f"\n{label}: max deviation {deviation.max():.3g} of a state's range; bit for bit: "
          f"{', '.join(exact) or 'none'}" + (f"; {others}" if others else ""))
    return deviation


@pytest.fixture(scope="module")
def native2(native_fmu_path, tmp_path_factory):
    return platforms.UnpackedFmu.of(native_fmu_path, tmp_path_factory.mktemp("native2"))


def test_the_fmi2_fmu_holds_a_binary_for_every_installed_compiler(native_fmu_path):
    expected = [t.fmi2 for t in fmi2_targets() if t.command() is not None]
    if in_ci():
        assert expected == ["linux64", "win64", "darwin64"]
    assert sorted(platforms_of(native_fmu_path)) == sorted(expected)


def test_linux64_master_equals_the_orchestrator(native2, example_target, masters, wine_env):
    flown = fly_on(platforms.FMI2_PLATFORMS["linux64"], native2, example_target, masters, wine_env)
    assert np.array_equal(flown, example_target[3])


def test_win64_under_wine_flies_the_example_target_like_linux64(native2, example_target, masters, wine_env):
    flown = fly_on(platforms.FMI2_PLATFORMS["win64"], native2, example_target, masters, wine_env)
    reference = example_target[3]
    assert flown.shape == reference.shape
    assert np.all(report("win64 (wine)", flown, reference) <= TOLERANCE)


def test_win64_dll_exports_what_linux64_exports_and_links_only_the_c_runtime(native2):
    win64 = _require(native2.binary(platforms.FMI2_PLATFORMS["win64"]), "apt-get install gcc-mingw-w64-x86-64")
    exported, imported = pe_exports(win64)
    assert exported == _elf_exports(native2.binary(platforms.FMI2_PLATFORMS["linux64"]))
    assert sorted(imported) == ["KERNEL32.dll", "msvcrt.dll"]


def _elf_exports(path):
    text = subprocess.run(["nm", "-D", "--defined-only", str(path)], capture_output=True, text=True,
                          check=True).stdout
    return {line.split()[-1] for line in text.splitlines() if line.split()[1] == "T"}


def check_dylib(path, cpu, linux_binary, imports=("exp", "log", "atan2", "cbrt")):
    """A macOS dylib of the right CPU, exporting exactly what the linux binary exports, linking only libSystem."""
    found = read_macho(_require(path, MACOS_EXTRA))
    assert (found.cpu, found.filetype) == (cpu, MH_DYLIB)
    assert found.exported - LINKER_SYMBOLS == _elf_exports(linux_binary)
    assert found.libraries == ["/usr/lib/libSystem.B.dylib"]
    assert found.min_macos == "11.0"
    assert set(imports) <= found.undefined   # the model's libm from libSystem (sin, cos may be __sincos)


def test_darwin64_dylib_is_an_x86_64_macho_exporting_the_fmi2_functions(native2):
    check_dylib(native2.folder / "binaries" / "darwin64" / f"{native2.identifier}.dylib", "x86_64",
                native2.binary(platforms.FMI2_PLATFORMS["linux64"]))


def test_a_missing_cross_compiler_leaves_its_platform_out_and_says_so(tmp_path, monkeypatch):
    """The build's summary line (printed by `trajmatch build` under each native FMU, see
    tests/native/test_native_cli.py) names what is missing and how to get it."""
    for name in ("x86_64-windows", "x86_64-darwin"):
        monkeypatch.setenv(TARGET_BY_NAME[name].variable, "/nonexistent/cc")
    result = ensure(NATIVE_VEHICLE, tmp_path / "RV6DOF_native.fmu")
    assert result.rebuilt and result.platforms == ("linux64",)
    assert result.summary() == (
        "RV6DOF_native.fmu: binaries for linux64; no win64 (apt-get install gcc-mingw-w64-x86-64, or set "
        "TRAJMATCH_CC_X86_64_WINDOWS); no darwin64 (pip install 'trajmatch[macos]', or set TRAJMATCH_CC_X86_64_DARWIN)")
    assert platforms_of(result.path) == ("linux64",)
    assert validate(result.path) == []
    monkeypatch.undo()                      # the compilers back: the FMU is stale, the next build completes it
    assert stored_hash(result.path) == result.source_hash != source_hash(NATIVE_VEHICLE)


# ---- FMI 3.0: build/RV6DOF_native3.fmu -------------------------------------------------

@pytest.fixture(scope="module")
def native3(tmp_path_factory):
    from orchestrator.builds.products import NATIVE3_VEHICLE, ensure

    return platforms.UnpackedFmu.of(ensure(NATIVE3_VEHICLE).path, tmp_path_factory.mktemp("native3"))


def test_x86_64_linux_fmi3_master_equals_the_orchestrator(native3, example_target, masters, wine_env):
    flown = fly_on(platforms.FMI3_PLATFORMS["x86_64-linux"], native3, example_target, masters, wine_env)
    assert np.array_equal(flown, example_target[3])


@pytest.mark.parametrize("platform", ["x86_64-windows", "aarch64-linux"])
def test_fmi3_binary_flies_the_example_target_like_linux64(platform, native3, example_target, masters, wine_env):
    flown = fly_on(platforms.FMI3_PLATFORMS[platform], native3, example_target, masters, wine_env)
    reference = example_target[3]
    assert flown.shape == reference.shape
    runner = platforms.FMI3_PLATFORMS[platform].runner
    assert np.all(report(f"{platform} ({'wine' if runner == 'wine' else 'qemu-user'})", flown, reference)
                  <= TOLERANCE)


def test_x86_64_windows_dll_exports_what_x86_64_linux_exports(native3):
    windows = _require(native3.binary(platforms.FMI3_PLATFORMS["x86_64-windows"]),
                       "apt-get install gcc-mingw-w64-x86-64")
    exported, imported = pe_exports(windows)
    assert exported == _elf_exports(native3.binary(platforms.FMI3_PLATFORMS["x86_64-linux"]))
    assert sorted(imported) == ["KERNEL32.dll", "msvcrt.dll"]


@pytest.mark.parametrize("platform, cpu", [("x86_64-darwin", "x86_64"), ("aarch64-darwin", "arm64")])
def test_darwin_dylibs_are_macho_of_their_cpu_exporting_the_fmi3_functions(platform, cpu, native3):
    check_dylib(native3.folder / "binaries" / platform / f"{native3.identifier}.dylib", cpu,
                native3.binary(platforms.FMI3_PLATFORMS["x86_64-linux"]))


# ---- the native thrust law: build/ThrustLaw_native.fmu ------------------------------------

@pytest.fixture(scope="module")
def law(tmp_path_factory):
    from orchestrator.builds.products import NATIVE_THRUST_LAW, ensure

    return platforms.UnpackedFmu.of(ensure(NATIVE_THRUST_LAW).path, tmp_path_factory.mktemp("law"))


def test_the_thrust_law_dll_under_wine_commands_the_linux64_thrust(law, masters, wine_env):
    """The inputs set before initialisation, one step: the thrust read before and after it."""
    from rv6dof.thrust_law import thrust_command

    inputs = {"a_ref": -20.3, "F_Ax_aero": -2000.7, "mass": 14.9, "thrust_max": 1.0e4}
    flown = {}
    for name in ("linux64", "win64"):
        platform = platforms.FMI2_PLATFORMS[name]
        _available(platforms.runner_command, platform)
        master = _available(masters, platform)
        flown[name] = platforms.fly(platform, master, law, inputs, ("thrust",), 1, 0.01,
                                    wine_env if platform.windows else None)
    expected = thrust_command("drag_compensation", 1.0e4, -20.3, -2000.7, 14.9)
    assert 0.0 < expected < 1.0e4
    assert flown["linux64"][:, 1].tolist() == flown["win64"][:, 1].tolist() == [expected, expected]


def test_the_thrust_law_dylib_is_an_x86_64_macho_exporting_the_fmi2_functions(law):
    check_dylib(law.folder / "binaries" / "darwin64" / f"{law.identifier}.dylib", "x86_64",
                law.binary(platforms.FMI2_PLATFORMS["linux64"]), imports=())
