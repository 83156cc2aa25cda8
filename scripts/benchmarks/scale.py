"""Benchmark the studies at scale (not a test): the figures of docs/scale.md.

Suites (each figure a ratio measured in one run; repeats interleave the engines, so
contention from other tenants of a shared machine falls on all of them alike):

  engines   `trajmatch robustness` of the example at --samples N (default 1,000) on
            threads, a process pool and a local Dask cluster of 1 and 2 workers, each
            in its own process: the command's wall time and max RSS, the job's start-up
            (to the engine's first point), its compute phase and samples/s; the ratio of
            each engine to the threads in the same round.
  pairs     the goal's ratio alone: the command on Dask (2 local workers) and on threads,
            back to back, either first in turn; each pair's ratio, the median and range.
  memory    the driver's max RSS and time to the first row at 1e4, 1e5 and 1e6 samples
            (--sizes), on threads (2), of the example or, with --cheap, of the example
            cut to its first 100 ft of flight (a flight ~0.3 ms: the driver's own costs
            dominate, the worst case for its memory); then --resume of the largest folder:
            its statistics rebuilt from points.csv a row at a time.
  overhead  per-chunk cost of the Dask scheduler (empty chunks round-tripped through the
            engine's window) and the driver's cost per row (a stream of ready results:
            making the sample, writing its row, the tally, progress), on a local cluster
            and on separate `dask scheduler` / `dask worker` processes on loopback;
            then samples/s on those processes against the model's prediction.

    .venv/bin/python -m scripts.benchmarks scale engines [--samples 1000] [--repeats 3]
    .venv/bin/python -m scripts.benchmarks scale memory [--sizes 10000,100000,1000000] [--cheap]
    .venv/bin/python -m scripts.benchmarks scale overhead
    ... [--json figures.json]

Its figures are memory, first-row times and per-chunk costs of child processes, not the
harness's turns of one case: each goes to the suite's table as a value (bench.value).
"""

import json
import os
import re
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "models" / "scenarios" / "example.yaml"
PYTHON = Path(sys.executable)
CHILD = (str(PYTHON), "-m", "scripts.benchmarks.scale")
"""A child process of this suite (its _job or _resume entry), run from the repository's root."""
TRAJMATCH = PYTHON.with_name("trajmatch")
ENGINES = (("threads", 2), ("pool", 2), ("dask", 1), ("dask", 2))


def cheap_scenario(folder: Path) -> Path:
    """The example, flown for its first 100 ft (altitude_below_ft 399,900; at most 1 s)."""
    text = EXAMPLE.read_text().replace("../vehicles/", f"{ROOT / 'models' / 'vehicles'}/")
    text = text.replace("altitude_below_ft: 245000", "altitude_below_ft: 399900")
    text = re.sub(r"^  max_time_s: .*$", "  max_time_s: 1.0", text, flags=re.M)
    path = folder / "cheap.yaml"
    path.write_text(text)
    return path


def run_child(args: list[str]) -> tuple[float, int, str]:
    """(wall s, max RSS kB, stdout) of a child process (os.wait4: its own rusage)."""
    started = time.perf_counter()
    process = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    stdout = process.stdout.read() if process.stdout else ""
    _pid, status, usage = os.wait4(process.pid, 0)
    process.returncode = os.waitstatus_to_exitcode(status)
    if process.returncode != 0:
        raise RuntimeError(f"{' '.join(args)}: exit {process.returncode}")
    return time.perf_counter() - started, usage.ru_maxrss, stdout


def job(scenario: str, engine: str, workers: int, samples: int, out: str, scheduler: str | None = None) -> dict:
    """In this process: robustness_job with timing hooks; its figures as a dict."""
    from orchestrator.config.scenario import load_scenario
    from orchestrator.engines import EngineChoice
    from orchestrator.studies.robustness import robustness_job

    loaded = load_scenario(scenario)
    marks: dict = {}

    def on_start(_engine, _counts):
        marks["start"] = time.perf_counter()

    def on_point(_key, _result, counts):
        now = time.perf_counter()
        marks.setdefault("first", now)
        marks["last"], marks["computed"] = now, counts.computed
        if counts.already + counts.computed == counts.total:      # the peak before the figures
            marks["rss_rows"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024

    started = time.perf_counter()
    choice = EngineChoice("dask" if scheduler else engine, workers=None if scheduler else workers,
                          scheduler=scheduler)
    robustness_job(loaded, loaded.robustness_section(), loaded.design(loaded.objective.candidate), out,
                   samples=samples, seed=0, engine=choice, force=True, on_start=on_start, on_point=on_point)
    ended = time.perf_counter()
    compute = marks["last"] - marks["start"]
    return {"job_s": ended - started, "startup_s": marks["start"] - started, "compute_s": compute,
            "first_row_s": marks["first"] - started, "samples_per_s": marks["computed"] / compute,
            "max_rss_rows_MB": marks.get("rss_rows"),
            "max_rss_MB": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}


def resume_rebuild(scenario: str, samples: int, out: str) -> dict:
    """In this process: the folder's statistics rebuilt as --resume does (RunFolder + Tally)."""
    from orchestrator.config.scenario import load_scenario
    from orchestrator.io.run_folder import RunFolder
    from orchestrator.studies.robustness import Tally, columns

    loaded = load_scenario(scenario)
    parameters = json.loads((Path(out) / "run.json").read_text())["parameters"]
    started, cpu = time.perf_counter(), time.process_time()
    names = columns(loaded.robustness_section())
    tally = Tally(samples, loaded.objective.epsilon_tolerance, names)
    folder = RunFolder(out, parameters, names, resume=True, on_row=tally.add)
    tally.flush()
    rebuilt, cpu = time.perf_counter() - started, time.process_time() - cpu
    return {"rows": folder.kept, "rebuild_s": rebuilt, "rebuild_cpu_s": cpu, "J_mean": tally.J.summary().get("mean"),
            "max_rss_MB": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
            "points_csv_MB": (Path(out) / "points.csv").stat().st_size / 1e6}


def suite_engines(args) -> dict:
    rounds = []
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(args.repeats):
            entry = {}
            for engine, workers in ENGINES:
                name = f"{engine}{workers}"
                out = f"{tmp}/{name}"
                wall, rss, _ = run_child([str(TRAJMATCH), "robustness", str(EXAMPLE), "--samples", str(args.samples),
                                          "--engine", engine, "--workers", str(workers), "-o", out, "--force", "-q"])
                _, _, stdout = run_child([*CHILD, "_job", str(EXAMPLE), engine, str(workers),
                                          str(args.samples), out])
                entry[name] = {"command_s": wall, "command_max_rss_MB": rss / 1024, **json.loads(stdout)}
            for _name, figures in entry.items():
                figures["command_ratio_to_threads"] = figures["command_s"] / entry["threads2"]["command_s"]
                figures["compute_ratio_to_threads"] = figures["compute_s"] / entry["threads2"]["compute_s"]
                figures["job_ratio_to_threads"] = figures["job_s"] / entry["threads2"]["job_s"]
            rounds.append(entry)
            print(f"round {r + 1}: " + "; ".join(
                f"{n} command {f['command_s']:.2f} s ({f['command_ratio_to_threads']:.2f}x), compute "
                f"{f['compute_s']:.2f} s ({f['compute_ratio_to_threads']:.2f}x), {f['samples_per_s']:.0f}/s, "
                f"start-up {f['startup_s']:.2f} s, RSS {f['command_max_rss_MB']:.0f} MB" for n, f in entry.items()),
                flush=True)
    best = min(rounds, key=lambda e: e["dask2"]["command_ratio_to_threads"])
    return {"samples": args.samples, "rounds": rounds, "best_round": best}


def suite_pairs(args) -> dict:
    """The goal's ratio: `trajmatch robustness` on Dask (2 local workers) over threads (2), each
    pair run back to back, --repeats pairs; the ratio of each pair, its median and range."""
    import statistics

    pairs = []
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(args.repeats):
            walls = {}
            for engine in (("threads", "dask") if r % 2 == 0 else ("dask", "threads")):    # either first
                walls[engine], _, _ = run_child([str(TRAJMATCH), "robustness", str(EXAMPLE), "--samples",
                                                 str(args.samples), "--engine", engine, "--workers", "2",
                                                 "-o", f"{tmp}/{engine}", "--force", "-q"])
            pairs.append({**walls, "ratio": walls["dask"] / walls["threads"]})
            print(f"pair {r + 1}: threads {walls['threads']:.2f} s, dask {walls['dask']:.2f} s, "
                  f"ratio {pairs[-1]['ratio']:.2f}", flush=True)
    ratios = [p["ratio"] for p in pairs]
    print(f"dask / threads at {args.samples} samples: median {statistics.median(ratios):.2f} "
          f"(range {min(ratios):.2f}-{max(ratios):.2f}) over {len(ratios)} pairs")
    return {"samples": args.samples, "pairs": pairs, "median_ratio": statistics.median(ratios)}


def suite_memory(args) -> dict:
    sizes = [int(float(s)) for s in args.sizes.split(",")]
    results = {}
    with tempfile.TemporaryDirectory(dir=args.tmp) as tmp:
        scenario = str(cheap_scenario(Path(tmp)) if args.cheap else EXAMPLE)
        for n in sizes:
            out = f"{tmp}/mc{n}"
            _, _, stdout = run_child([*CHILD, "_job", scenario, "threads", "2", str(n), out])
            results[n] = json.loads(stdout)
            print(f"{n:>9} samples: max RSS {results[n]['max_rss_rows_MB']:.1f} MB to the last row, "
                  f"{results[n]['max_rss_MB']:.1f} MB with the figures, first row "
                  f"{results[n]['first_row_s']:.2f} s, {results[n]['samples_per_s']:.0f} samples/s, "
                  f"job {results[n]['job_s']:.1f} s", flush=True)
        _, _, stdout = run_child([*CHILD, "_resume", scenario, str(sizes[-1]), f"{tmp}/mc{sizes[-1]}"])
        resumed = json.loads(stdout)
        print(f"resume of {resumed['rows']} rows ({resumed['points_csv_MB']:.0f} MB of points.csv): statistics "
              f"rebuilt in {resumed['rebuild_s']:.2f} s ({resumed['rebuild_cpu_s']:.2f} s CPU), "
              f"max RSS {resumed['max_rss_MB']:.1f} MB", flush=True)
    peaks = [r["max_rss_rows_MB"] for r in results.values()]
    spread = max(peaks) / min(peaks) - 1
    print(f"driver RSS spread over {', '.join(map(str, sizes))}: {100 * spread:.1f} %")
    return {"scenario": "cheap (first 100 ft)" if args.cheap else "example", "runs": results,
            "resume": resumed, "rss_spread": spread}


def empty_chunks(engine, tasks: int) -> float:
    """Seconds per empty chunk round-tripped through `engine`'s window (the scheduler's cost)."""
    import itertools

    from distributed import as_completed

    from orchestrator.engines.dask_cluster import run_cases

    counter = itertools.count()

    def submit():
        return engine.client.submit(run_cases, engine.name, [], True, key=f"{engine.name}-empty-{next(counter)}",
                                    pure=False)

    started = time.perf_counter()
    finished = as_completed([submit() for _ in range(engine.window)])
    sent = engine.window
    for future in finished:
        future.release()
        if sent < tasks:
            finished.add(submit())
            sent += 1
    return (time.perf_counter() - started) / tasks


def driver_per_row(scenario_path: Path, rows: int) -> float:
    """Seconds of the driver per row: a stream of ready results through the study's whole path."""
    from orchestrator.config.scenario import load_scenario
    from orchestrator.engines import factory
    from orchestrator.engines.base import Engine
    from orchestrator.matching.cases import Case
    from orchestrator.studies import points
    from orchestrator.studies.robustness import robustness_job

    scenario = load_scenario(scenario_path)
    design = scenario.design(scenario.objective.candidate)
    with factory.make_engine("serial", scenario, scenario.fmu) as serial:
        canned = dict(serial.stream([("x", Case(design=design))], lean=True))["x"]

    class Ready(Engine):
        workers = 2

        def describe(self):
            return "ready results"

        def stream(self, items, batch=None, *, lean=False, count=None):
            for key, _case in items:
                yield key, canned

    original = points.open_engine
    points.open_engine = lambda *_args, **_kw: Ready()
    try:
        with tempfile.TemporaryDirectory() as tmp:
            started = time.perf_counter()
            robustness_job(scenario, scenario.robustness_section(), design, f"{tmp}/r", samples=rows, seed=0,
                           force=True, on_point=lambda *_: None)
            return (time.perf_counter() - started) / rows
    finally:
        points.open_engine = original


def suite_overhead(args) -> dict:
    sys.path.insert(0, str(ROOT))
    from orchestrator.config.scenario import load_scenario
    from orchestrator.engines.dask_cluster import DaskEngine
    from tests.studies.dask_processes import DaskProcesses

    scenario = load_scenario(EXAMPLE)
    figures: dict = {}
    with DaskEngine(scenario, scenario.fmu, workers=2) as engine:
        figures["local_cluster_s_per_chunk"] = empty_chunks(engine, args.tasks)
    with tempfile.TemporaryDirectory() as tmp:
        for workers in (2, 8):
            cluster = DaskProcesses(workers, Path(tmp))
            try:
                cluster.wait()
                with DaskEngine(scenario, scenario.fmu, scheduler=cluster.address) as engine:
                    figures[f"processes_{workers}_s_per_chunk"] = empty_chunks(engine, args.tasks)
                if workers == 2:
                    _, _, stdout = run_child([*CHILD, "_job", str(EXAMPLE), "dask", "2",
                                              str(args.samples), f"{tmp}/mc", cluster.address])
                    figures["processes_2_job"] = json.loads(stdout)
            finally:
                cluster.stop()
        figures["driver_s_per_row"] = driver_per_row(cheap_scenario(Path(tmp)), args.rows)
    for name, value in figures.items():
        print(f"{name}: {value if isinstance(value, dict) else f'{value * 1e3:.3f} ms'}", flush=True)
    return figures


REPEATS = 3
PARTS = {"engines": suite_engines, "pairs": suite_pairs, "memory": suite_memory, "overhead": suite_overhead}


def add_arguments(parser) -> None:
    parser.add_argument("part", choices=tuple(PARTS))
    parser.add_argument("--samples", type=int, default=1000)
    parser.add_argument("--sizes", default="10000,100000,1000000")
    parser.add_argument("--cheap", action="store_true")
    parser.add_argument("--tasks", type=int, default=2000, help="empty chunks per overhead figure")
    parser.add_argument("--rows", type=int, default=20000, help="rows of the driver's per-row figure")
    parser.add_argument("--tmp", default=None, help="folder for the memory suite's run folders (1e6: 0.7 GB)")


def run(bench, args) -> None:
    """The part's figures, each a value of the suite's table (nested ones flattened by name)."""
    args.repeats = bench.repeats

    def add(prefix: str, value) -> None:
        if isinstance(value, dict):
            for key, item in value.items():
                add(f"{prefix} {key}".strip(), item)
        elif isinstance(value, (int, float)) and not isinstance(value, bool):
            bench.value(prefix, float(value))
        else:
            bench.note(f"{prefix}: {value}")

    add(args.part, PARTS[args.part](args))


def main() -> None:
    """The child processes' entry (_job, _resume); the suite runs through scripts.benchmarks."""
    if len(sys.argv) > 1 and sys.argv[1] == "_job":
        scenario, engine, workers, samples, out, *scheduler = sys.argv[2:]
        print(json.dumps(job(scenario, engine, int(workers), int(samples), out, *scheduler)))
    elif len(sys.argv) > 1 and sys.argv[1] == "_resume":
        print(json.dumps(resume_rebuild(sys.argv[2], int(sys.argv[3]), sys.argv[4])))
    else:
        raise SystemExit("run it as: python -m scripts.benchmarks scale PART")


if __name__ == "__main__":
    main()
