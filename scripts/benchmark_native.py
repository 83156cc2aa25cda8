"""Benchmark build/RV6DOF_native.fmu against build/RV6DOF.fmu in one run (not a test).

The example (the FMU defaults: full-weight vehicle at 400,000 ft, 7,000 m/s,
flight-path angle -25 deg) flown to 245,000 ft on a 0.01 s grid (1559 steps),
through fmpy's raw fmi2DoStep / fmi2GetReal with preallocated ctypes arrays as
orchestrator.fmi.master does. Per FMU, medians over --repeats flights:
  full loop      doStep + getReal of every output (26) per step (the master's loop)
  doStep alone   the same 1559 doSteps, no getReal
  getReal alone  1559 getReals of every output at one state (no new observations)
  call overhead  1559 getReals of 0 values: fmpy/ctypes and the Python loop, no FMU work
Then instantiate + initialise + free cycles: resident memory (VmRSS) growth.
--earth spherical or wgs84 flies the example over a round Earth from latitude0
0.5 rad, longitude0 -1.0 rad (the default: the method's flat Earth).

    .venv/bin/python scripts/benchmark_native.py [--repeats 7] [--cycles 2000] [--earth wgs84]
"""

import argparse
import statistics
import time
from pathlib import Path

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave, fmi2Real, fmi2ValueReference

from orchestrator.builds.products import NATIVE_VEHICLE, VEHICLE, ensure

STEP = 0.01
FLOOR_M = 245_000 * 0.3048


def rss_kib() -> int:
    """Resident set size of this process (KiB), from /proc/self/status."""
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1])
    raise RuntimeError("no VmRSS in /proc/self/status")


class Bench:
    """One FMU instance driven through fmpy's raw C functions."""

    def __init__(self, fmu: Path, name: str, earth: str = "flat"):
        md = read_model_description(str(fmu))
        by_name = {v.name: v.valueReference for v in md.modelVariables}
        self.earth_vr, self.earth = by_name["earth"], earth
        self.site_vrs = (by_name["latitude0"], by_name["longitude0"])
        self.guid, self.identifier = md.guid, md.coSimulation.modelIdentifier
        self.unzipped = extract(str(fmu))
        outputs = [v for v in md.modelVariables if v.causality == "output"]
        self.vrs = (fmi2ValueReference * len(outputs))(*[v.valueReference for v in outputs])
        self.values = (fmi2Real * len(outputs))()
        self.n = len(outputs)
        self.altitude = [v.name for v in outputs].index("altitude")
        self.slave = FMU2Slave(guid=self.guid, unzipDirectory=self.unzipped, instanceName=name,
                               modelIdentifier=self.identifier)
        self.slave.instantiate()

    def initialise(self):
        slave = self.slave
        slave.reset()
        slave.setupExperiment(startTime=0.0)
        set_earth(slave, self.earth_vr, self.site_vrs, self.earth)
        slave.enterInitializationMode()
        slave.exitInitializationMode()

    def full_loop(self):
        """(seconds, steps) of doStep + getReal down to the floor."""
        self.initialise()
        do_step, get_real, c = self.slave.fmi2DoStep, self.slave.fmi2GetReal, self.slave.component
        vrs, values, n_out, ia = self.vrs, self.values, self.n, self.altitude
        start = time.perf_counter()
        n = 0
        while True:
            do_step(c, n * STEP, STEP, 1)
            get_real(c, vrs, n_out, values)
            n += 1
            if values[ia] <= FLOOR_M:
                break
        return time.perf_counter() - start, n

    def do_step_alone(self, steps):
        self.initialise()
        do_step, c = self.slave.fmi2DoStep, self.slave.component
        start = time.perf_counter()
        for n in range(steps):
            do_step(c, n * STEP, STEP, 1)
        return time.perf_counter() - start

    def get_real_alone(self, steps, count=None):
        self.initialise()
        get_real, c, vrs, values = self.slave.fmi2GetReal, self.slave.component, self.vrs, self.values
        n_out = self.n if count is None else count
        get_real(c, vrs, n_out, values)
        start = time.perf_counter()
        for _ in range(steps):
            get_real(c, vrs, n_out, values)
        return time.perf_counter() - start

    def free(self):
        self.slave.freeInstance()


def set_earth(slave, earth_vr: int, site_vrs: tuple[int, int], earth: str) -> None:
    """Select the Earth model; a round one starts at latitude0 0.5 rad, longitude0 -1.0 rad."""
    if earth != "flat":
        slave.setString([earth_vr], [earth])
        slave.setReal(list(site_vrs), [0.5, -1.0])


def timings(bench: Bench, repeats: int) -> dict:
    full = [bench.full_loop() for _ in range(repeats)]
    steps = full[0][1]
    return {
        "steps": steps,
        "full": statistics.median(t for t, _ in full),
        "do_step": statistics.median(bench.do_step_alone(steps) for _ in range(repeats)),
        "get_real": statistics.median(bench.get_real_alone(steps) for _ in range(repeats)),
        "overhead": statistics.median(bench.get_real_alone(steps, count=0) for _ in range(repeats)),
    }


def memory_growth(fmu: Path, cycles: int, earth: str) -> tuple[int, int, float]:
    """(RSS KiB after a 10 % warm-up, RSS KiB after `cycles` more, seconds per cycle) of
    instantiate + initialise + 10 steps + free."""
    md = read_model_description(str(fmu))
    unzipped = extract(str(fmu))
    slave = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, instanceName="cycle",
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
    seconds = (time.perf_counter() - start) / cycles
    return before, rss_kib(), seconds


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--python-repeats", type=int, default=3)
    parser.add_argument("--cycles", type=int, default=2000)
    parser.add_argument("--python-cycles", type=int, default=100)
    parser.add_argument("--earth", choices=("flat", "spherical", "wgs84"), default="flat")
    args = parser.parse_args()
    python_fmu, native_fmu = ensure(VEHICLE).path, ensure(NATIVE_VEHICLE).path
    native, python = Bench(native_fmu, "native", args.earth), Bench(python_fmu, "python", args.earth)
    results = {"native": timings(native, args.repeats), "python": timings(python, args.python_repeats)}
    native.free()
    python.free()

    steps = results["native"]["steps"]
    assert results["python"]["steps"] == steps, results
    print(f"example ({args.earth} Earth): {steps} steps of {STEP} s to 245,000 ft; medians; us per step")
    print(f"{'':30s} {'native':>10s} {'python':>10s} {'ratio':>8s}")
    rows = ((f"full loop (doStep + getReal {native.n})", "full"), ("doStep alone", "do_step"),
            (f"getReal {native.n} alone (cached)", "get_real"), ("call overhead (getReal 0)", "overhead"))
    for label, key in rows:
        n, p = (results[k][key] / steps * 1e6 for k in ("native", "python"))
        print(f"{label:30s} {n:10.2f} {p:10.2f} {p / n:8.1f}")
    for name in ("native", "python"):
        r = results[name]
        observe = r["full"] - r["do_step"] - r["get_real"]
        print(f"{name}: trajectory {r['full'] * 1e3:.2f} ms; per step FMU work ~ doStep "
              f"{r['do_step'] / steps * 1e6:.2f}"
              f" + observations {max(observe, 0.0) / steps * 1e6:.2f} us; master call overhead "
              f"~ {2 * r['overhead'] / steps * 1e6:.2f} us (two calls)")
    for label, fmu, cycles in (("native", native_fmu, args.cycles), ("python", python_fmu, args.python_cycles)):
        before, after, seconds = memory_growth(fmu, cycles, args.earth)
        print(f"{label}: {cycles} x (instantiate + initialise + 10 steps + free): RSS {before} -> {after} KiB "
              f"({(after - before) / cycles * 1024:+.1f} B per cycle), {seconds * 1e3:.3f} ms per cycle")


if __name__ == "__main__":
    main()
