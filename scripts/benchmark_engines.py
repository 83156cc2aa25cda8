"""The engines side by side on the studies, in one run (not a test).

    .venv/bin/python scripts/benchmark_engines.py [--grid 41x41] [--samples 1000] [--robust 32]
        [--engines serial,threads,pool,dask] [--workers 2] [--repeats 1]

For each engine (serial; threads, pool and dask with --workers): the example's
performance surface (--grid, no cuts) and its Monte Carlo (--samples) through
surface_job / robustness_job, the real study code writing every row and plot:
  start-up  from the job's start to the engine's first case (evaluators,
            processes or the cluster started);
  compute   first case to last result;
  total     the whole job, plots included.
Then `trajmatch optimize example --robust N` as a command per engine kind (one figure
worker, TRAJMATCH_DRAW=1, the command's choice on an idle 2-core machine)
(--workers; serial = one worker): its wall and CPU time, and the job's own wall
time (result.json: without the interpreter's start, imports and outputs).
CPU times are this process's (the studies) or the command's; "other processes"
is the CPU the rest of the machine used meanwhile (/proc/stat): a figure
measured beside other work is not an idle machine's. Prints the speed-ups of each engine over
serial (compute phase), checks that every engine's rows equal serial's, and
the share of the serial compute phase spent outside the compiled loop (holding
the GIL): the bound on what threads can gain, which a loaded machine (other
processes taking the cores) cannot show in wall times.
"""

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from orchestrator.config.scenario import load_scenario
from orchestrator.engines import EngineChoice
from orchestrator.io.run_folder import read_points
from orchestrator.jobs import scenario_fmu
from orchestrator.studies.robustness import robustness_job
from orchestrator.studies.surface import plan_surface, surface_job

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "models" / "scenarios" / "example.yaml"
TRAJMATCH = Path(sys.executable).with_name("trajmatch")


class LoopClock:
    """Seconds spent inside the compiled loop (the GIL released) while installed."""

    def __init__(self):
        from orchestrator.fmi.stepping import load_loop_library

        self.library = load_loop_library()
        self.inside = 0.0
        self.run = self.library.tm_run if self.library is not None else None

    def __enter__(self):
        if self.library is not None:
            def timed(plan, _run=self.run):
                began = time.perf_counter()
                try:
                    return _run(plan)
                finally:
                    self.inside += time.perf_counter() - began

            self.library.tm_run = timed
        return self

    def __exit__(self, *_exc):
        if self.library is not None:
            self.library.tm_run = self.run


def machine_cpu() -> float:
    """CPU seconds every process of the machine has used (Linux /proc/stat; nan elsewhere)."""
    try:
        fields = Path("/proc/stat").read_text().split("\n", 1)[0].split()[1:]
    except OSError:
        return float("nan")
    user, nice, system, _idle, _iowait, irq, softirq, steal = (int(f) for f in fields[:8])
    return (user + nice + system + irq + softirq + steal) / os.sysconf("SC_CLK_TCK")


def own_cpu() -> float:
    """CPU seconds of this process and its finished children."""
    me, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime + children.ru_utime + children.ru_stime


class OtherLoad:
    """CPU seconds the machine's other processes used while installed (a busy machine shows)."""

    def __enter__(self):
        self.machine, self.own = machine_cpu(), own_cpu()
        return self

    def __exit__(self, *_exc):
        self.seconds = max(0.0, (machine_cpu() - self.machine) - (own_cpu() - self.own))


def timed_job(job, out: Path) -> dict:
    marks: dict = {}

    def on_start(_engine, _counts):
        marks["start"], marks["start_cpu"] = time.perf_counter(), time.process_time()

    def on_point(_key, _result, _counts):
        marks["last"], marks["last_cpu"] = time.perf_counter(), time.process_time()

    began, began_cpu = time.perf_counter(), time.process_time()
    with LoopClock() as clock, OtherLoad() as other:
        job(out, on_start, on_point)
    total, total_cpu = time.perf_counter() - began, time.process_time() - began_cpu
    return {"startup": marks["start"] - began, "compute": marks["last"] - marks["start"], "total": total,
            "compute_cpu": marks["last_cpu"] - marks["start_cpu"], "total_cpu": total_cpu,
            "in_loop": clock.inside, "rows": read_points(out), "other": other.seconds}


def best_of(repeats: int, measure) -> dict:
    """The run with the shortest compute phase of `repeats` runs of measure()."""
    return min((measure() for _ in range(max(1, repeats))), key=lambda r: r["compute"])


def robust_command(kind: str, workers: int, samples: int, out: Path) -> tuple[float, float, float, float]:
    """(wall, CPU, the job's own wall time from result.json, other processes' CPU) of
    `trajmatch optimize --robust`."""
    extra = ["--workers", "1"] if kind == "serial" else ["--workers", str(workers), "--engine", kind]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    began = time.perf_counter()
    with OtherLoad() as other:
        # one figure worker, what the command starts on an idle 2-core machine, fixed so that
        # the runs compare
        subprocess.run([str(TRAJMATCH), "optimize", str(EXAMPLE), "-o", str(out), "--force", "--quiet",
                        "--robust", str(samples), *extra], check=True, capture_output=True, text=True,
                       env={**os.environ, "TRAJMATCH_DRAW": "1"})
    wall = time.perf_counter() - began
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    job = json.loads((out / "result.json").read_text()).get("wall_time_s", float("nan"))
    return wall, cpu, job, other.seconds


def flight_ceiling(scenario, fmu, flights: int = 300) -> float:
    """Speed-up of 2 threads each flying `flights` candidate flights (the instance's start,
    the flight and its scoring; no engine, no rows written) over one thread flying them:
    what the machine allows two threads at most."""
    import threading

    from orchestrator.matching.cases import CaseEvaluator

    design = scenario.design(scenario.objective.candidate)
    evaluators = [CaseEvaluator(scenario, fmu) for _ in range(2)]
    try:
        def fly_all(evaluator):
            for _ in range(flights):
                evaluator.evaluate(design)

        fly_all(evaluators[0])
        began = time.perf_counter()
        fly_all(evaluators[0])
        one = time.perf_counter() - began
        threads = [threading.Thread(target=fly_all, args=(e,)) for e in evaluators]
        began = time.perf_counter()
        for thread in threads:
            thread.start()
        for thread in threads:
            thread.join()
        return 2 * one / (time.perf_counter() - began)
    finally:
        for evaluator in evaluators:
            evaluator.close()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--grid", default="41x41")
    parser.add_argument("--samples", type=int, default=1000)
    parser.add_argument("--robust", type=int, default=32, help="N of optimize --robust (0: skip)")
    parser.add_argument("--engines", default="serial,threads,pool,dask")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--repeats", type=int, default=1, help="runs of each measure; the fastest is kept")
    args = parser.parse_args()
    scenario = load_scenario(EXAMPLE)
    scenario_fmu(scenario)
    plan = plan_surface(scenario, grid=tuple(int(n) for n in args.grid.split("x")), cut_points=0)
    robustness = scenario.robustness_section()
    design = scenario.design(scenario.objective.candidate)
    kinds = args.engines.split(",")
    results: dict = {}
    with tempfile.TemporaryDirectory(prefix="trajmatch-engines-") as work:
        for kind in kinds:
            choice = EngineChoice(kind, workers=None if kind == "serial" else args.workers)
            surface_out, carlo_out = Path(work) / f"s-{kind}", Path(work) / f"r-{kind}"
            surface = best_of(args.repeats, lambda c=choice, o=surface_out: timed_job(lambda out, s, p: surface_job(
                scenario, plan, out, engine=c, force=True, on_start=s, on_point=p), o))
            carlo = best_of(args.repeats, lambda c=choice, o=carlo_out: timed_job(lambda out, s, p: robustness_job(
                scenario, robustness, design, out, samples=args.samples, seed=1, engine=c, force=True,
                on_start=s, on_point=p), o))
            nan = float("nan")
            robust = min((robust_command(kind, args.workers, args.robust, Path(work) / f"o-{kind}")
                          for _ in range(args.repeats)), key=lambda r: r[0]) if args.robust else (nan, nan, nan, nan)
            results[kind] = {"surface": surface, "monte carlo": carlo, "robust": robust}
            print(f"{kind:8s} surface {len(plan.points)} pts: start-up {surface['startup']:5.2f} s, compute "
                  f"{surface['compute']:5.2f} s (CPU {surface['compute_cpu']:5.2f}), total {surface['total']:5.2f} s "
                  f"(CPU {surface['total_cpu']:5.2f}; other processes {surface['other']:4.2f})\n{'':8s} Monte Carlo "
                  f"{args.samples}: start-up {carlo['startup']:5.2f} s, compute {carlo['compute']:5.2f} s (CPU "
                  f"{carlo['compute_cpu']:5.2f}), total {carlo['total']:5.2f} s (CPU {carlo['total_cpu']:5.2f}; other "
                  f"processes {carlo['other']:4.2f})\n{'':8s} optimize --robust {args.robust}: {robust[0]:5.2f} s "
                  f"(CPU {robust[1]:5.2f}; the job itself {robust[2]:5.2f} s; other processes {robust[3]:4.2f})",
                  flush=True)
    with OtherLoad() as other:
        ceiling = max(flight_ceiling(scenario, scenario_fmu(scenario)) for _ in range(max(1, args.repeats)))
    print(f"the machine's ceiling: 2 threads flying the example's candidate 300 times each, {ceiling:.2f}x one "
          f"thread (other processes {other.seconds:.2f} s CPU meanwhile)")
    serial = results.get("serial")
    if serial is None:
        return
    for study in ("surface", "monte carlo"):
        held = 1 - serial[study]["in_loop"] / serial[study]["compute"]
        print(f"serial {study}: {100 * held:.0f} % of the compute phase holds the GIL (outside the compiled "
              f"loop): {args.workers} threads can be at most {min(args.workers, 1 / held):.2f}x serial")
    for kind, r in results.items():
        same = all(r[s]["rows"] == serial[s]["rows"] for s in ("surface", "monte carlo"))
        speed = serial["surface"]["compute"] / r["surface"]["compute"]
        print(f"{kind:8s} speed-up over serial (compute): surface {speed:.2f}x, "
              f"Monte Carlo {serial['monte carlo']['compute'] / r['monte carlo']['compute']:.2f}x; "
              f"total: {serial['surface']['total'] / r['surface']['total']:.2f}x, "
              f"{serial['monte carlo']['total'] / r['monte carlo']['total']:.2f}x; rows equal serial's: {same}")


if __name__ == "__main__":
    main()
