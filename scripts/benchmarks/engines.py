"""The engines side by side on the studies; Dask on 1 and 2 workers against a serial loop.

For each engine of --engines (serial, the baseline; threads, pool and dask with
--workers), in turns: the example's performance surface (--grid, no cuts) and its Monte
Carlo (--samples) through surface_job / robustness_job, the real study code writing every
row and plot:
  compute   first case to last result (the job's own, reported by on_start/on_point);
  start-up  from the job's start to the engine's first case (evaluators, processes or
            the cluster started) and total, the whole job, plots included.
Checks that every engine's rows equal serial's. The share of the serial compute phase
spent outside the compiled loop (holding the GIL) bounds what threads can gain, which a
loaded machine cannot show in wall times; the machine's ceiling: two threads flying the
example's candidate 300 times each against one thread.
Then `trajmatch optimize example --robust N` (--robust, 0: skip) as a command per engine
kind (figures in a worker, TRAJMATCH_DRAW=1; serial = one worker): wall and CPU.
--dask-overhead: the surface flown by a plain serial loop in this process (Evaluator.
evaluate, nothing written), the baseline, against surface_job on Dask with 1 and 2
workers: the engine's per-point overhead (goal < 10 %) in wall and CPU time (the
workers' and this process's: client, scheduler, CSV), the speed-up of 2 workers over 1
(goal >= 1.7 on 2 cores); checks the rows equal the loop's scores bit for bit.
--engines none skips the studies (with --dask-overhead: that alone). --fmu python runs
the studies on the python FMU instead.
"""

import os
import tempfile
import time
from pathlib import Path

from .harness import EXAMPLE, TRAJMATCH, command_cpu, in_threads

REPEATS = 1


def add_arguments(parser) -> None:
    parser.add_argument("--grid", default="41x41")
    parser.add_argument("--samples", type=int, default=1000)
    parser.add_argument("--robust", type=int, default=32, help="N of optimize --robust (0: skip)")
    parser.add_argument("--engines", default="serial,threads,pool,dask", help="none: only --dask-overhead")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--fmu", choices=("native", "python"), default=None)
    parser.add_argument("--dask-overhead", action="store_true", help="Dask on 1 and 2 workers against a loop")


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


class Study:
    """One study job on one engine, sampled by Bench.compare: its compute phase is the sample."""

    def __init__(self, job, out: Path):
        self.job, self.out, self.runs = job, out, []

    def __call__(self) -> tuple[float, float]:
        from orchestrator.io.run_folder import read_points

        marks: dict = {}

        def on_start(_engine, _counts):
            marks["start"], marks["start_cpu"] = time.perf_counter(), time.process_time()

        def on_point(_key, _result, _counts):
            marks["last"], marks["last_cpu"] = time.perf_counter(), time.process_time()

        began = time.perf_counter()
        with LoopClock() as clock:
            self.job(self.out, on_start, on_point)
        self.runs.append({"startup": marks["start"] - began, "total": time.perf_counter() - began,
                          "compute": marks["last"] - marks["start"], "in_loop": clock.inside,
                          "rows": read_points(self.out)})
        return marks["last"] - marks["start"], marks["last_cpu"] - marks["start_cpu"]

    @property
    def best(self) -> dict:
        return min(self.runs, key=lambda r: r["compute"])


def flight_ceiling(scenario, fmu, flights: int = 300) -> float:
    """Speed-up of 2 threads each flying `flights` candidate flights (no engine, no rows
    written) over one thread flying them: what the machine allows two threads at most."""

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
        return 2 * one / in_threads(fly_all, evaluators)
    finally:
        for evaluator in evaluators:
            evaluator.close()


def run(bench, args) -> None:
    import dataclasses

    from orchestrator.config.scenario import load_scenario
    from orchestrator.engines import EngineChoice
    from orchestrator.jobs import scenario_fmu
    from orchestrator.paths import FMU_KINDS
    from orchestrator.studies.robustness import robustness_job
    from orchestrator.studies.surface import plan_surface, surface_job

    scenario = load_scenario(EXAMPLE)
    if args.fmu:
        scenario = dataclasses.replace(scenario, fmu=FMU_KINDS[args.fmu])
    fmu = scenario_fmu(scenario)
    plan = plan_surface(scenario, grid=tuple(int(n) for n in args.grid.split("x")), cut_points=0)
    robustness = scenario.robustness_section()
    design = scenario.design(scenario.objective.candidate)
    kinds = [] if args.engines == "none" else args.engines.split(",")
    with tempfile.TemporaryDirectory(prefix="trajmatch-engines-") as work:
        studies: dict[str, dict[str, Study]] = {"surface": {}, "monte carlo": {}}
        for kind in kinds:
            choice = EngineChoice(kind, workers=None if kind == "serial" else args.workers)
            studies["surface"][kind] = Study(lambda out, s, p, c=choice: surface_job(
                scenario, plan, out, engine=c, force=True, on_start=s, on_point=p), Path(work) / f"s-{kind}")
            studies["monte carlo"][kind] = Study(lambda out, s, p, c=choice: robustness_job(
                scenario, robustness, design, out, samples=args.samples, seed=1, engine=c, force=True,
                on_start=s, on_point=p), Path(work) / f"r-{kind}")
        sizes = {"surface": f"{len(plan.points)} points", "monte carlo": f"{args.samples} samples"}
        for study, by_kind in studies.items():
            bench.compare({f"{study} ({sizes[study]}), {kind}: compute": s for kind, s in by_kind.items()})
            serial = by_kind.get("serial")
            for kind, s in by_kind.items():
                best = s.best
                bench.value(f"{study}, {kind}: start-up, total", best["startup"], "s", f"total {best['total']:.2f} s")
                if serial is not None:
                    bench.check(f"{study}, {kind}: rows equal serial's", best["rows"] == serial.best["rows"])
            if serial is not None:
                held = 1 - serial.best["in_loop"] / serial.best["compute"]
                bench.value(f"{study}, serial: compute phase holding the GIL", 100 * held, "%",
                            f"{args.workers} threads at most {min(args.workers, 1 / held):.2f}x serial")
        if args.robust:
            commands = {}
            for kind in kinds:
                out = Path(work) / f"o-{kind}"
                extra = ["--workers", "1"] if kind == "serial" else ["--workers", str(args.workers), "--engine", kind]
                argv = [str(TRAJMATCH), "optimize", str(EXAMPLE), "-o", str(out), "--force", "--quiet",
                        "--robust", str(args.robust), *extra] + (["--fmu", args.fmu] if args.fmu else [])
                commands[f"optimize --robust {args.robust}, {kind}"] = (
                    lambda a=argv: command_cpu(a, {**os.environ, "TRAJMATCH_DRAW": "1"}))
            bench.compare(commands)
    bench.value("the machine's ceiling: 2 threads flying the candidate 300 times each",
                max(flight_ceiling(scenario, fmu) for _ in range(bench.repeats)), "x", "over one thread")
    if args.dask_overhead:
        dask_overhead(bench, scenario, fmu, plan)


def dask_overhead(bench, scenario, fmu, plan) -> None:
    """A serial loop in this process against surface_job on Dask with 1 and 2 workers."""
    from orchestrator.engines import EngineChoice
    from orchestrator.io.run_folder import read_points
    from orchestrator.matching.evaluation import Evaluator
    from orchestrator.studies.surface import surface_job

    def cpu_seconds() -> float:
        times = os.times()
        return times.user + times.system

    n, designs, evaluations, figures = len(plan.points), [p.design for p in plan.points], [], {}

    def serial_loop():
        with Evaluator(scenario, fmu) as evaluator:
            started, cpu = time.perf_counter(), cpu_seconds()
            evaluations[:] = [evaluator.evaluate(d) for d in designs]
            return time.perf_counter() - started, cpu_seconds() - cpu

    def dask(workers: int, out: Path):
        marks: dict = {}

        def on_start(engine, _counts):
            marks["engine"], marks["workers_cpu"] = engine, engine.client.run(cpu_seconds)
            marks["start"], marks["cpu"] = time.perf_counter(), cpu_seconds()

        def on_point(_key, _result, counts):
            marks["last"], marks["cpu_last"] = time.perf_counter(), cpu_seconds()
            if counts.computed == counts.total:
                after = marks["engine"].client.run(cpu_seconds)
                marks["workers_cpu_s"] = sum(after[w] - marks["workers_cpu"].get(w, 0.0) for w in after)

        surface_job(scenario, plan, out, engine=EngineChoice("dask", workers=workers), force=True,
                    on_start=on_start, on_point=on_point)
        figures[workers] = {"rows": read_points(out), "client_cpu": marks["cpu_last"] - marks["cpu"],
                            "workers_cpu": marks["workers_cpu_s"]}
        return marks["last"] - marks["start"], marks["workers_cpu_s"] + marks["cpu_last"] - marks["cpu"]

    with tempfile.TemporaryDirectory(prefix="trajmatch-bench-") as work:
        timings = bench.compare({"surface, serial loop in this process": serial_loop,
                                 "surface, dask 1 worker: compute": lambda: dask(1, Path(work) / "w1"),
                                 "surface, dask 2 workers: compute": lambda: dask(2, Path(work) / "w2")},
                                unit="ms/point", scale=1e3, per=n)
    loop, one, two = timings.values()
    bench.ratio("dask: 2 workers over 1 (compute)", one.best, two.best, "goal >= 1.7 on 2 cores")
    bench.value("dask: 1 worker's overhead over the loop, wall", 100 * (one.best / loop.best - 1), "%", "goal < 10 %")
    bench.value("dask: 1 worker's overhead over the loop, CPU", 100 * (min(one.cpu) / min(loop.cpu) - 1), "%",
                f"this process {1e3 * figures[1]['client_cpu'] / n:.2f} ms/point")
    for workers, run in figures.items():
        bench.check(f"dask {workers}: rows equal the loop's scores bit for bit", all(
            row["J"] == repr(e.J) and row["epsilon"] == repr(e.epsilon)
            for p, e in zip(plan.points, evaluations, strict=False) for row in [run["rows"][p.key]]))
