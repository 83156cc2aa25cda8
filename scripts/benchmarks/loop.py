"""A trajectory through the master (compiled and Python loop) against a bare C master.

The example at the FMU defaults (1,559 steps of 0.01 s, the 11 states read after each
step) on build/RV6DOF_native.fmu, --flights trajectories per sample, in turns:
  bare C master   scripts/bare_master.c: dlopen, reset + initialise, then fmi2DoStep +
                  fmi2GetReal per step; no Python in the process (the baseline)
  master, C loop  FmuInstance.run (reset, parameters, initialise through fmpy, then the
                  compiled loop) with TRAJMATCH_LOOP=c
  master, Python  the same with TRAJMATCH_LOOP=python (a tenth of the flights)
  python FMU      the master's run of build/RV6DOF.fmu (--python-flights)
Per trajectory, medians over a sample's flights; "initialise" is reset + initialisation
alone; the bare master also times instantiate + initialise + free of a second instance
while one lives (the tables shared, fmu_src/native/table_cache.c). The goal: master
<= 1.3x bare. Checks that the masters' final states equal the bare master's. Last, two
threads fly their own instances at once: the share of the wall time both spend inside
the compiled loop together (the GIL released) shows the overlap even where a shared
machine hides it in wall times.
"""

import json
import os
import statistics
import subprocess
import time
from pathlib import Path

from .harness import ROOT, in_threads

REPEATS = 3
BARE_MASTER = ROOT / "scripts" / "bare_master.c"
STEPS, STEP = 1559, 0.01


def add_arguments(parser) -> None:
    parser.add_argument("--flights", type=int, default=200, help="trajectories per sample")
    parser.add_argument("--python-flights", type=int, default=3, help="of the python FMU (0: skip)")


class BareMaster:
    """scripts/bare_master.c compiled against the native FMU, extracted to `work`."""

    def __init__(self, fmu: Path, work: Path, vrs: list[int]):
        import zipfile
        from xml.etree import ElementTree

        from orchestrator.builds.toolchains import fmi_header_dir, host_compiler

        with zipfile.ZipFile(fmu) as archive:
            archive.extractall(work / "fmu")
            self.guid = ElementTree.fromstring(archive.read("modelDescription.xml")).get("guid")
        self.executable = work / "bare_master"
        subprocess.run([*host_compiler(), "-O2", "-std=c11", "-D_POSIX_C_SOURCE=200809L", "-I", str(fmi_header_dir()),
                        str(BARE_MASTER), "-o", str(self.executable), "-ldl"], check=True)
        self.library = work / "fmu" / "binaries" / "linux64" / f"{fmu.stem}.so"
        self.resources, self.vrs = (work / "fmu" / "resources").as_uri(), vrs
        self.last: dict = {}

    def fly(self, flights: int) -> float:
        done = subprocess.run([str(self.executable), str(self.library), self.resources, str(self.guid), str(STEPS),
                               str(flights), *map(str, self.vrs)], capture_output=True, text=True, check=True)
        self.last = json.loads(done.stdout)
        return self.last["trajectory_s"]


class Master:
    """One FmuSession's instance flown by FmuInstance.run with TRAJMATCH_LOOP = loop."""

    def __init__(self, fmu: Path, loop: str):
        from orchestrator.fmi.master import FmuSession

        self.loop = loop
        os.environ["TRAJMATCH_LOOP"] = loop
        self.session = FmuSession(fmu, ("a",))
        self.instance = self.session.instances["a"]
        self.final: list = []

    def fly(self, flights: int) -> float:
        from rv6dof.frames import STATE_NAMES

        os.environ["TRAJMATCH_LOOP"] = self.loop
        seconds = []
        for _ in range(flights):
            began = time.perf_counter()
            outcome = self.instance.run({}, STATE_NAMES, STEP, n_steps=STEPS)
            seconds.append(time.perf_counter() - began)
            assert outcome.ok, outcome.message
        self.final = list(outcome.trajectory.values[-1])
        return statistics.median(seconds)

    def initialise(self, times: int) -> float:
        seconds = []
        for _ in range(times):
            began = time.perf_counter()
            self.instance.initialise({})
            seconds.append(time.perf_counter() - began)
        return statistics.median(seconds)

    def close(self) -> None:
        self.session.close()


def two_threads(fmu: Path, flights: int) -> tuple[float, float]:
    """(wall s, s both threads were inside the compiled loop at once) of two threads, each
    with its own session, flying `flights` trajectories each."""

    from orchestrator.fmi.master import FmuSession
    from orchestrator.fmi.stepping import load_loop_library
    from rv6dof.frames import STATE_NAMES

    os.environ["TRAJMATCH_LOOP"] = "c"
    library = load_loop_library()
    run, spans = library.tm_run, []

    def timed(plan):
        began = time.perf_counter()
        try:
            return run(plan)
        finally:
            spans.append((began, time.perf_counter()))

    sessions = [FmuSession(fmu, ("a",)) for _ in range(2)]
    library.tm_run = timed
    try:
        def work(session):
            for _ in range(flights):
                session.instances["a"].run({}, STATE_NAMES, STEP, n_steps=STEPS)

        wall = in_threads(work, sessions)
    finally:
        library.tm_run = run
        for session in sessions:
            session.close()
    depth, last, both = 0, 0.0, 0.0
    for t, change in sorted([(a, 1) for a, _ in spans] + [(b, -1) for _, b in spans]):
        if depth == 2:
            both += t - last
        depth, last = depth + change, t
    return wall, both


def run(bench, args) -> None:
    import tempfile

    from orchestrator.builds.products import NATIVE_VEHICLE, STEPPER, VEHICLE, ensure
    from orchestrator.fmi.master import FmuSession
    from rv6dof.frames import STATE_NAMES

    fmu = ensure(NATIVE_VEHICLE).path
    ensure(STEPPER)
    with FmuSession(fmu, ("probe",)) as session:
        vrs = [session.variables[n].valueReference for n in STATE_NAMES]
    flights = args.flights
    with tempfile.TemporaryDirectory() as work:
        bare = BareMaster(fmu, Path(work), vrs)
        compiled, python = Master(fmu, "c"), Master(fmu, "python")
        cases = {"bare C master": lambda: bare.fly(flights), "master, C loop": lambda: compiled.fly(flights),
                 "master, Python loop": lambda: python.fly(max(flights // 10, 5))}
        if args.python_flights:
            python_fmu = Master(ensure(VEHICLE).path, "c")
            cases["master, python FMU"] = lambda: python_fmu.fly(args.python_flights)
        bench.note(f"example at the FMU defaults: {STEPS} steps, 11 states per step; per trajectory, medians of "
                   f"{flights}")
        timings = bench.compare(cases, unit="ms", scale=1e3)
        for name, timing in timings.items():
            bench.value(f"{name}, per step", timing.best / STEPS * 1e6, "us")
        bench.value("bare C master: initialise", bare.last["initialise_s"] * 1e3, "ms")
        bench.value("master, C loop: initialise", compiled.initialise(flights) * 1e3, "ms")
        bench.value("bare C master: instantiate + initialise + free of a second instance (tables shared)",
                    bare.last["instantiate_s"] * 1e3, "ms")
        for master in (compiled, python):
            bench.check(f"master, {master.loop} loop: final state equals the bare master's",
                        master.final == list(bare.last["final"]))
            master.close()
    wall, both = two_threads(fmu, flights)
    bench.value(f"two threads x {flights} trajectories", wall, "s")
    bench.value("  both inside the compiled loop at once", 100 * both / wall, "%", "of that wall time")
