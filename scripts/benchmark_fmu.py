"""Benchmark the RV6DOF FMU against the direct core (not a test).

The example start state (the FMU defaults: 400,000 ft, 7,000 m/s, flight-path
angle -25 deg, 3 deg angle of attack, spin 1 rev/s, full-weight vehicle) flown
to 245,000 ft on a 0.01 s grid. Prints microseconds per doStep (with one
getReal of all outputs, and of the 11 states only), seconds per trajectory
and the FMU/direct ratio; medians over --repeats runs.

    .venv/bin/python scripts/benchmark_fmu.py [--repeats 7]
"""

import argparse
import statistics
import time

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave, fmi2Real, fmi2ValueReference
from profile_core import FLOOR_M, STEP, benchmark_case  # the same trajectory as the core profile

from orchestrator.builds.products import VEHICLE, ensure

STATES = ("X", "Y", "Z", "psi", "theta", "u", "v", "w", "p_bar", "q", "r")


def fly_fmu(slave, names, variables):
    """One trajectory through fmpy: reset, initialise, doStep + one getReal per step."""
    vrs = [variables[n].valueReference for n in names]
    vr_array = (fmi2ValueReference * len(vrs))(*vrs)
    values = (fmi2Real * len(vrs))()
    iz = names.index("Z")
    slave.reset()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    do_step, get_real, component = slave.fmi2DoStep, slave.fmi2GetReal, slave.component
    start = time.perf_counter()
    n = 0
    while True:
        do_step(component, n * STEP, STEP, 1)
        get_real(component, vr_array, len(vrs), values)
        n += 1
        if -values[iz] <= FLOOR_M:
            break
    return time.perf_counter() - start, n


def fly_direct():
    from rv6dof.simulation import fly

    model, state0 = benchmark_case()
    start = time.perf_counter()
    flight = fly(state0, model, step=STEP, stop_altitude=FLOOR_M)
    return time.perf_counter() - start, len(flight.times) - 1


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args()
    fmu = str(ensure(VEHICLE).path)
    md = read_model_description(fmu)
    variables = {v.name: v for v in md.modelVariables}
    outputs = [v.name for v in md.modelVariables if v.causality == "output"]
    slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(fmu), instanceName="bench",
                      modelIdentifier=md.coSimulation.modelIdentifier)
    slave.instantiate()
    rows = {}
    for label, names in (("FMU, getReal of all 22 outputs", outputs),
                         ("FMU, getReal of the 11 states", list(STATES))):
        runs = [fly_fmu(slave, names, variables) for _ in range(args.repeats)]
        rows[label] = (statistics.median(t for t, _ in runs), runs[0][1])
    direct = [fly_direct() for _ in range(args.repeats)]
    rows["direct core (rv6dof.simulation.fly)"] = (statistics.median(t for t, _ in direct), direct[0][1])
    slave.terminate()
    slave.freeInstance()

    direct_time = rows["direct core (rv6dof.simulation.fly)"][0]
    print(f"example trajectory, 400,000 -> 245,000 ft, step {STEP} s, median of {args.repeats}")
    print(f"{'path':40s} {'steps':>6s} {'us/step':>9s} {'ms/traj':>9s} {'/direct':>8s}")
    for label, (seconds, steps) in rows.items():
        print(f"{label:40s} {steps:6d} {seconds / steps * 1e6:9.1f} {seconds * 1e3:9.1f} "
              f"{seconds / direct_time:8.2f}")


if __name__ == "__main__":
    main()
