"""Per trajectory: the master (compiled loop, Python loop) against a bare C master, in one run.

    .venv/bin/python scripts/benchmark_loop.py [--repeats 200] [--rounds 3]

The example at the FMU defaults (1,559 steps of 0.01 s, the 11 states read
after each step) on build/RV6DOF_native.fmu:
  bare C master   scripts/bare_master.c: dlopen, reset + initialise, then
                  fmi2DoStep + fmi2GetReal per step; no Python in the process
  master, C loop  FmuInstance.run (reset, parameters, initialise through fmpy,
                  then the compiled loop) with TRAJMATCH_LOOP=c
  master, Python  the same with TRAJMATCH_LOOP=python
Medians over --repeats trajectories, the best of --rounds interleaved rounds
(bare, master, bare, master, ...); "initialise" is reset + initialisation
alone; the bare master also times instantiate + initialise + free of a second
instance while one lives (the tables shared, fmu_src/native/table_cache.c).
Prints the ratios to the bare master (the goal: master <= 1.3x bare). Last,
two threads fly their own instances at once: the share of the wall time both
spend inside the compiled loop together (the GIL released) shows the overlap
even where a shared machine hides it in wall times.
"""

import argparse
import json
import os
import statistics
import subprocess
import tempfile
import time
import zipfile
from pathlib import Path
from xml.etree import ElementTree

import numpy as np

from orchestrator.builds.products import NATIVE_VEHICLE, STEPPER, ensure
from orchestrator.builds.toolchains import fmi_header_dir
from orchestrator.fmi.master import FmuSession
from rv6dof.frames import STATE_NAMES

ROOT = Path(__file__).resolve().parents[1]
BARE_MASTER = ROOT / "scripts" / "bare_master.c"
STEPS, STEP = 1559, 0.01


def bare_master(fmu: Path, work: Path, vrs: list[int], repeats: int) -> dict:
    with zipfile.ZipFile(fmu) as archive:
        archive.extractall(work / "fmu")
        guid = ElementTree.fromstring(archive.read("modelDescription.xml")).get("guid")
    executable = work / "bare_master"
    subprocess.run(["cc", "-O2", "-std=c11", "-D_POSIX_C_SOURCE=200809L", "-I", str(fmi_header_dir()),
                    str(BARE_MASTER), "-o", str(executable), "-ldl"], check=True)
    library = work / "fmu" / "binaries" / "linux64" / f"{fmu.stem}.so"
    done = subprocess.run([str(executable), str(library), (work / "fmu" / "resources").as_uri(), guid,
                           str(STEPS), str(repeats), *map(str, vrs)], capture_output=True, text=True, check=True)
    return json.loads(done.stdout)


def master(fmu: Path, loop: str, repeats: int) -> dict:
    os.environ["TRAJMATCH_LOOP"] = loop
    with FmuSession(fmu, ("a",)) as session:
        instance = session.instances["a"]
        flights, starts = [], []
        for _ in range(repeats):
            started = time.perf_counter()
            outcome = instance.run({}, STATE_NAMES, STEP, n_steps=STEPS)
            flights.append(time.perf_counter() - started)
            assert outcome.ok, outcome.message
        for _ in range(repeats):
            started = time.perf_counter()
            instance.initialise({})
            starts.append(time.perf_counter() - started)
        final = outcome.trajectory.values[-1]
    return {"trajectory_s": statistics.median(flights), "initialise_s": statistics.median(starts),
            "final": list(final)}


def two_threads(fmu: Path, flights: int) -> dict:
    """Two threads, each with its own session, flying `flights` trajectories each through the
    compiled loop: wall time, and how long both were inside the loop at once (the GIL released:
    the overlap the cores allow, whatever else the machine runs)."""
    import threading

    from orchestrator.fmi.stepping import load_loop_library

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

        threads = [threading.Thread(target=work, args=(s,)) for s in sessions]
        started = time.perf_counter()
        for thread in threads:
            thread.start()
        for thread in threads:
            thread.join()
        wall = time.perf_counter() - started
    finally:
        library.tm_run = run
        for session in sessions:
            session.close()
    depth, last, both = 0, 0.0, 0.0
    for t, change in sorted([(a, 1) for a, _ in spans] + [(b, -1) for _, b in spans]):
        if depth == 2:
            both += t - last
        depth, last = depth + change, t
    return {"wall_s": wall, "both_in_loop_s": both}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=200)
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    fmu = ensure(NATIVE_VEHICLE).path
    ensure(STEPPER)
    with FmuSession(fmu, ("probe",)) as session:
        vrs = [session.variables[n].valueReference for n in STATE_NAMES]
    rounds: dict[str, list[dict]] = {"bare C master": [], "master, C loop": []}
    with tempfile.TemporaryDirectory() as work:
        for _ in range(args.rounds):     # interleaved: a shared machine's load falls on both alike
            rounds["bare C master"].append(bare_master(fmu, Path(work), vrs, args.repeats))
            rounds["master, C loop"].append(master(fmu, "c", args.repeats))
    results = {label: min(runs, key=lambda r: r["trajectory_s"]) for label, runs in rounds.items()}
    results["master, Python loop"] = master(fmu, "python", max(args.repeats // 10, 5))
    bare = results["bare C master"]
    pair = two_threads(fmu, args.repeats)
    print(f"bare C master: instantiate + initialise + free of a second instance (tables shared): "
          f"{bare['instantiate_s'] * 1e3:.4f} ms")
    print(f"example at the FMU defaults: {STEPS} steps, 11 states per step; medians of {args.repeats} (ms)")
    print(f"{'':22s} {'trajectory':>11s} {'initialise':>11s} {'per step us':>12s} {'/ bare':>7s}")
    for label, r in results.items():
        same = "" if np.array_equal(r["final"], bare["final"]) else "  (final state differs!)"
        print(f"{label:22s} {r['trajectory_s'] * 1e3:11.3f} {r['initialise_s'] * 1e3:11.4f} "
              f"{r['trajectory_s'] / STEPS * 1e6:12.3f} {r['trajectory_s'] / bare['trajectory_s']:7.2f}{same}")
    print(f"two threads x {args.repeats} trajectories: {pair['wall_s']:.3f} s wall, both inside the compiled "
          f"loop at once {100 * pair['both_in_loop_s'] / pair['wall_s']:.0f} % of it")


if __name__ == "__main__":
    main()
