"""The example `optimize` command's wall time, and where it goes.

1. As commands, each its own process, in turns: `trajmatch --help`; `trajmatch optimize
   models/scenarios/example.yaml -o runs/benchmark/optimize --force --quiet` with its
   figures in a worker (TRAJMATCH_DRAW=1, the command's choice with a second core), in
   the command's process (TRAJMATCH_DRAW=inline, the baseline) and, with --fmu-python,
   with the python FMU; with --against DIR, another checkout's command (DIR/.venv, its
   build/) in the same turns, inline and as it chooses: the ratio of a change measured
   in one run. Wall and CPU (the command's and its children's).
2. The same optimisation in one fresh interpreter per sample, inline, timed by phase: the
   imports the command's computing needs, the job up to its printed result (of which:
   time inside FmuInstance.run), the CSVs, matplotlib's import with the first figure,
   each figure, report.html and result.json. Wall and CPU seconds; on a shared machine
   the wall times carry the other processes' load, the CPU times much less.
"""

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

from .harness import EXAMPLE, ROOT, TRAJMATCH, command_cpu

REPEATS = 5
OUT = ROOT / "runs" / "benchmark" / "optimize"
PHASES = ("imports (no matplotlib)", "job up to the printed result", "trajectories (FmuInstance.run)",
          "CSV writing", "matplotlib import", "channels.png", "flight.png", "J_history.png", "report.html",
          "result JSON", "total in process")


def add_arguments(parser) -> None:
    parser.add_argument("--fmu-python", action="store_true", help="also the command with --fmu python")
    parser.add_argument("--against", type=Path, default=None,
                        help="another checkout (its .venv and build/): its command in the same turns")
    parser.add_argument("--inside", action="store_true", help=argparse.SUPPRESS)


def inside() -> dict:
    """The phases, measured in this (fresh) interpreter, every output drawn inline."""
    marks: dict[str, float] = {}
    started, cpu = time.perf_counter(), time.process_time()
    from orchestrator import jobs
    from orchestrator.config.scenario import load_scenario
    from orchestrator.fmi import master
    from orchestrator.io.output_folder import OutputFolder
    from orchestrator.jobs import flights, optimize  # noqa: F401  (their bindings are timed)
    from orchestrator.report import experiment_outputs, html, plots  # noqa: F401

    marks["imports (no matplotlib)"] = time.perf_counter() - started
    marks["imports (no matplotlib) cpu"] = time.process_time() - cpu

    def timed(owner, name: str, key: str) -> None:
        """Time `name` wherever the orchestrator binds it (where it is defined and where imported)."""
        function = getattr(owner, name, None)
        if function is None:
            holders = [m for n, m in list(sys.modules.items()) if n.startswith("orchestrator.")
                       and callable(getattr(m, name, None))]
            assert holders, f"no orchestrator module binds {name}"
            function = getattr(holders[0], name)
            for holder in holders:
                if getattr(holder, name) is function:
                    timed(holder, name, key)
            return

        def wrapper(*args, **kwargs):
            began, began_cpu = time.perf_counter(), time.process_time()
            try:
                return function(*args, **kwargs)
            finally:
                marks[key] = marks.get(key, 0.0) + time.perf_counter() - began
                marks[f"{key} cpu"] = marks.get(f"{key} cpu", 0.0) + time.process_time() - began_cpu

        setattr(owner, name, wrapper)

    timed(master.FmuInstance, "run", "trajectories (FmuInstance.run)")
    for name, key in (("write_trajectories_csv", "CSV writing"), ("channel_figure", "channels.png"),
                      ("flight_figure", "flight.png"), ("history_figure", "J_history.png"),
                      ("write_run_report", "report.html"), ("write_result", "result JSON")):
        timed(None, name, key)
    scenario = load_scenario(EXAMPLE)
    results = {}

    def on_result(summary):
        results.update(printed=time.perf_counter() - began, printed_cpu=time.process_time() - began_cpu)
        warm, warm_cpu = time.perf_counter(), time.process_time()
        import matplotlib.backends.backend_agg  # noqa: F401
        import matplotlib.figure  # noqa: F401

        marks["matplotlib import"] = time.perf_counter() - warm
        marks["matplotlib import cpu"] = time.process_time() - warm_cpu

    with OutputFolder(OUT, True, [str(EXAMPLE)]) as out:
        began, began_cpu = time.perf_counter(), time.process_time()
        jobs.optimize_job(scenario, out, listeners=jobs.Listeners(on_result=on_result))
    marks["job up to the printed result"] = results["printed"]
    marks["job up to the printed result cpu"] = results["printed_cpu"]
    marks["total in process"] = time.perf_counter() - started
    marks["total in process cpu"] = time.process_time() - cpu
    return marks


def run(bench, args) -> None:
    if args.inside:
        print(json.dumps(inside()))
        raise SystemExit(0)
    OUT.parent.mkdir(parents=True, exist_ok=True)
    optimize = [str(TRAJMATCH), "optimize", str(EXAMPLE), "-o", str(OUT), "--force", "--quiet"]
    unset = {k: v for k, v in os.environ.items() if k != "TRAJMATCH_DRAW"}
    cases = {"optimize example, figures inline": lambda: command_cpu(optimize, {**unset, "TRAJMATCH_DRAW": "inline"}),
             "optimize example, figures in a worker": lambda: command_cpu(optimize, {**unset, "TRAJMATCH_DRAW": "1"}),
             "trajmatch --help": lambda: command_cpu([str(TRAJMATCH), "--help"], unset)}
    if args.against is not None:
        other = args.against.resolve()
        theirs = [str(other / ".venv" / "bin" / "trajmatch"), "optimize", str(other / EXAMPLE.relative_to(ROOT)),
                  "-o", str(OUT.with_name("optimize-against")), "--force", "--quiet"]
        cases[f"{other}: optimize example, figures inline"] = lambda: command_cpu(
            theirs, {**unset, "TRAJMATCH_DRAW": "inline"}, cwd=other)
        cases[f"{other}: optimize example, as it chooses"] = lambda: command_cpu(theirs, unset, cwd=other)
    if args.fmu_python:
        cases["optimize example, --fmu python, in a worker"] = lambda: command_cpu(
            optimize + ["--fmu", "python"], {**unset, "TRAJMATCH_DRAW": "1"})
    bench.compare(cases)
    samples = []

    def phases():
        done = subprocess.run([sys.executable, "-m", "scripts.benchmarks", "command", "--inside"], cwd=ROOT,
                              check=True, capture_output=True, text=True)
        samples.append(json.loads(done.stdout.strip().splitlines()[-1]))
        return samples[-1]["total in process"], samples[-1]["total in process cpu"]

    bench.time("optimize example in one interpreter, inline", phases)
    marks = min(samples, key=lambda m: m["total in process"])
    total = marks["total in process"]
    bench.note("its phases, the sample with the shortest total (the job's phase includes the trajectories):")
    for key in PHASES:
        bench.value(f"  {key}", marks.get(key, 0.0), "s",
                    f"{100 * marks.get(key, 0.0) / total:.0f} %, CPU {marks.get(f'{key} cpu', 0.0):.3f} s")
