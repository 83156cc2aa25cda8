"""One example trajectory through each FMU and the direct core; memory; builds.

The example (the FMU defaults: full-weight vehicle at 400,000 ft, 7,000 m/s, flight-path
angle -25 deg) flown to 245,000 ft on a 0.01 s grid, through fmpy's raw fmi2DoStep /
fmi2GetReal with preallocated ctypes arrays as orchestrator.fmi.master does:
  trajectory     doStep + getReal of every output per step (the master's loop), for the
                 native and the python FMU; the python FMU reading the 11 states only;
                 the direct core (rv6dof.simulation.fly): the baseline
  per step       native against python: the full loop, doStep alone, getReal of every
                 output alone (cached), the call overhead (getReal of 0 values: fmpy,
                 ctypes and the Python loop), in us per step
  memory         --cycles of instantiate + initialise + 10 steps + free: resident memory
                 (VmRSS, Linux) growth per cycle and ms per cycle
  --build        the three native FMUs built from scratch into a scratch folder (build/
                 left alone) and each platform's compilation of the vehicle's sources;
                 --cold-zig gives zig an empty cache (its first run builds macOS stubs)
--earth spherical or wgs84 flies over a round Earth from latitude0 0.5 rad, longitude0
-1.0 rad (default: the method's flat Earth).
"""

import time
from pathlib import Path

REPEATS = 7
STEP = 0.01
FLOOR_M = 245_000 * 0.3048
STATES = ("X", "Y", "Z", "psi", "theta", "u", "v", "w", "p_bar", "q", "r")


def add_arguments(parser) -> None:
    parser.add_argument("--earth", choices=("flat", "spherical", "wgs84"), default="flat")
    parser.add_argument("--cycles", type=int, default=2000, help="native instantiations (python: a twentieth)")
    parser.add_argument("--build", action="store_true", help="also time the native FMUs' builds")
    parser.add_argument("--cold-zig", action="store_true", help="--build with an empty zig cache")


class Instance:
    """One FMU instance driven through fmpy's raw C functions, reading `names` (None: every output)."""

    def __init__(self, fmu: Path, label: str, earth: str, names=None):
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave, fmi2Real, fmi2ValueReference

        md = read_model_description(str(fmu))
        by_name = {v.name: v.valueReference for v in md.modelVariables}
        self.earth_vr, self.earth = by_name["earth"], earth
        self.site_vrs = (by_name["latitude0"], by_name["longitude0"])
        names = names or [v.name for v in md.modelVariables if v.causality == "output"]
        self.n = len(names)
        self.vrs = (fmi2ValueReference * self.n)(*[by_name[n] for n in names])
        self.values = (fmi2Real * self.n)()
        self.altitude = names.index("altitude") if "altitude" in names else None
        self.z = names.index("Z")
        self.slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(fmu)), instanceName=label,
                               modelIdentifier=md.coSimulation.modelIdentifier)
        self.slave.instantiate()

    def initialise(self) -> None:
        slave = self.slave
        slave.reset()
        slave.setupExperiment(startTime=0.0)
        set_earth(slave, self.earth_vr, self.site_vrs, self.earth)
        slave.enterInitializationMode()
        slave.exitInitializationMode()

    def full_loop(self) -> float:
        """Seconds of doStep + getReal down to the floor (self.steps: how many)."""
        self.initialise()
        do_step, get_real, c = self.slave.fmi2DoStep, self.slave.fmi2GetReal, self.slave.component
        vrs, values, n_out = self.vrs, self.values, self.n
        below = (lambda: values[self.altitude] <= FLOOR_M) if self.altitude is not None else \
            (lambda: -values[self.z] <= FLOOR_M)
        start = time.perf_counter()
        n = 0
        while True:
            do_step(c, n * STEP, STEP, 1)
            get_real(c, vrs, n_out, values)
            n += 1
            if below():
                break
        self.steps = n
        return time.perf_counter() - start

    def do_step_alone(self, steps: int) -> float:
        self.initialise()
        do_step, c = self.slave.fmi2DoStep, self.slave.component
        start = time.perf_counter()
        for n in range(steps):
            do_step(c, n * STEP, STEP, 1)
        return time.perf_counter() - start

    def get_real_alone(self, steps: int, count: int | None = None) -> float:
        self.initialise()
        get_real, c, vrs, values = self.slave.fmi2GetReal, self.slave.component, self.vrs, self.values
        n_out = self.n if count is None else count
        get_real(c, vrs, n_out, values)
        start = time.perf_counter()
        for _ in range(steps):
            get_real(c, vrs, n_out, values)
        return time.perf_counter() - start

    def free(self) -> None:
        self.slave.freeInstance()


def set_earth(slave, earth_vr: int, site_vrs: tuple[int, int], earth: str) -> None:
    """Select the Earth model; a round one starts at latitude0 0.5 rad, longitude0 -1.0 rad."""
    if earth != "flat":
        slave.setString([earth_vr], [earth])
        slave.setReal(list(site_vrs), [0.5, -1.0])


def fly_direct() -> float:
    """Seconds of the example through rv6dof.simulation.fly (flat Earth)."""
    from orchestrator.paths import ATMOSPHERE_TABLE, DEFAULT_AERO_DATABASE
    from rv6dof.assembly import assemble
    from rv6dof.simulation import fly

    model, state0 = assemble({"aero_database": str(DEFAULT_AERO_DATABASE)}, ATMOSPHERE_TABLE.parent)
    start = time.perf_counter()
    fly(state0, model, step=STEP, stop_altitude=FLOOR_M)
    return time.perf_counter() - start


def rss_kib() -> int | None:
    """Resident set size of this process (KiB), from /proc/self/status; None elsewhere."""
    try:
        lines = Path("/proc/self/status").read_text().splitlines()
    except OSError:
        return None
    return next((int(line.split()[1]) for line in lines if line.startswith("VmRSS:")), None)


def memory_growth(fmu: Path, cycles: int, earth: str) -> tuple[int | None, int | None, float]:
    """(RSS KiB after a 10 % warm-up, after `cycles` more, seconds per cycle) of instantiate +
    initialise + 10 steps + free."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(str(fmu))
    slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(fmu)), instanceName="cycle",
                      modelIdentifier=md.coSimulation.modelIdentifier)
    by_name = {v.name: v.valueReference for v in md.modelVariables}

    def cycle():
        slave.instantiate()
        slave.setupExperiment(startTime=0.0)
        set_earth(slave, by_name["earth"], (by_name["latitude0"], by_name["longitude0"]), earth)
        slave.enterInitializationMode()
        slave.exitInitializationMode()
        for n in range(10):
            slave.fmi2DoStep(slave.component, n * STEP, STEP, 1)
        slave.terminate()
        slave.fmi2FreeInstance(slave.component)   # fmpy's freeInstance would also unload the library

    for _ in range(max(1, cycles // 10)):
        cycle()
    before = rss_kib()
    start = time.perf_counter()
    for _ in range(cycles):
        cycle()
    return before, rss_kib(), (time.perf_counter() - start) / cycles


def run(bench, args) -> None:
    from orchestrator.builds.products import NATIVE_VEHICLE, VEHICLE, ensure

    python_fmu, native_fmu = ensure(VEHICLE).path, ensure(NATIVE_VEHICLE).path
    native = Instance(native_fmu, "native", args.earth)
    python = Instance(python_fmu, "python", args.earth)
    states = Instance(python_fmu, "states", args.earth, list(STATES))
    native.full_loop()
    steps = native.steps
    bench.note(f"example ({args.earth} Earth): {steps} steps of {STEP} s to 245,000 ft")
    cases = {"native FMU, every output": native.full_loop, "python FMU, every output": python.full_loop,
             "python FMU, the 11 states": states.full_loop}
    if args.earth == "flat":
        cases = {"direct core (rv6dof.simulation.fly)": fly_direct, **cases}
    bench.compare(cases, unit="ms", scale=1e3)
    bench.check("python FMU: as many steps as native", python.steps == steps, f"{python.steps} and {steps}")
    parts = {"doStep alone": lambda i: i.do_step_alone(steps),
             f"getReal {native.n} alone (cached)": lambda i: i.get_real_alone(steps),
             "call overhead (getReal 0)": lambda i: i.get_real_alone(steps, 0)}
    for label, part in parts.items():
        bench.compare({f"native, {label}": lambda p=part: p(native), f"python, {label}": lambda p=part: p(python)},
                      unit="us/step", scale=1e6, per=steps, repeats=min(bench.repeats, 3))
    for instance in (native, python, states):
        instance.free()
    for label, fmu, cycles in (("native", native_fmu, args.cycles), ("python", python_fmu, max(1, args.cycles // 20))):
        before, after, seconds = memory_growth(fmu, cycles, args.earth)
        growth = None if before is None or after is None else (after - before) / cycles * 1024
        bench.value(f"{label}: RSS growth per instantiate + initialise + 10 steps + free", growth, "B",
                    f"{cycles} cycles, RSS {before} -> {after} KiB")
        bench.value(f"{label}: one such cycle", seconds * 1e3, "ms")
    if args.build or args.cold_zig:
        builds(bench, args.cold_zig)


def builds(bench, cold_zig: bool) -> None:
    """The three native FMUs from scratch (two compilations at a time), then each platform's
    compilation of the vehicle's FMI 3 sources."""
    import os
    import tempfile
    import zipfile

    from orchestrator.builds.products import NATIVE3_VEHICLE, NATIVE_THRUST_LAW, NATIVE_VEHICLE, ensure
    from orchestrator.builds.toolchains import TARGETS, available, compile_target

    with tempfile.TemporaryDirectory(prefix="trajmatch_build_bench_") as work:
        folder = Path(work)
        if cold_zig:
            os.environ["ZIG_GLOBAL_CACHE_DIR"] = str(folder / "zig-cache")
        fmus = []

        def build_all():
            fmus[:] = [ensure(NATIVE_VEHICLE, folder / "RV6DOF_native.fmu", force=True),
                       ensure(NATIVE3_VEHICLE, folder / "RV6DOF_native3.fmu", force=True),
                       ensure(NATIVE_THRUST_LAW, folder / "ThrustLaw_native.fmu", force=True)]

        bench.time("the three native FMUs from scratch", build_all, repeats=1)
        sources = folder / "sources"
        sources.mkdir()
        with zipfile.ZipFile(fmus[1].path) as archive:
            for name in archive.namelist():
                if name.startswith("sources/") and name.endswith((".c", ".h")):
                    (sources / Path(name).name).write_bytes(archive.read(name))
        found, missing = available(TARGETS)
        for target, command in found.items():
            bench.time(f"{target.fmi3}: the vehicle's FMI 3 sources compiled",
                       lambda t=target, c=command: compile_target(t, c, sources, folder / f"probe{t.suffix}"),
                       repeats=1)
        for target in missing:
            bench.note(f"{target.fmi3}: no compiler ({target.install})")
    for result in fmus:
        bench.note(result.summary())
