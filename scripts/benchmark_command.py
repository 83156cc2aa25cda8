"""Where the `optimize` example command's wall time goes (not a test).

    .venv/bin/python scripts/benchmark_command.py [--repeats 3]

1. As commands, each its own process, best of --repeats wall times: `trajmatch
   --help`; `trajmatch optimize models/scenarios/example.yaml -o
   runs/benchmark/optimize --force --quiet` as the command chooses its figure
   workers (TRAJMATCH_DRAW unset), with two, with one, and with
   TRAJMATCH_DRAW=inline (everything in one process).
2. The same optimisation in one fresh interpreter, inline, timed by phase: the
   imports the command's computing needs (no matplotlib), the job up to its
   printed result (of which: time inside FmuInstance.run), the CSVs, matplotlib's
   import and first figure (what a worker does while the command computes), each
   figure, report.html and result.json. Wall and CPU seconds; on a shared
   machine the wall times carry the other processes' load, the CPU times much
   less. Then the same figures as a worker draws them after the result: made
   ahead (plots.prepare_run_figures, timed), then given their data.
"""

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "models" / "scenarios" / "example.yaml"
OUT = ROOT / "runs" / "benchmark" / "optimize"
TRAJMATCH = Path(sys.executable).with_name("trajmatch")
PHASES = ["imports (no matplotlib)", "job up to the printed result", "trajectories (FmuInstance.run)",
          "CSV writing", "matplotlib import + first figure", "channels.png", "flight.png", "J_history.png",
          "report.html", "result JSON", "total in process"]


def best_wall(command: list[str], repeats: int, env=None) -> float:
    best = float("inf")
    for _ in range(repeats):
        started = time.perf_counter()
        subprocess.run(command, check=True, capture_output=True, text=True, env=env)
        best = min(best, time.perf_counter() - started)
    return best


def inside() -> dict:
    """The phases, measured in this (fresh) interpreter, every output drawn inline."""
    marks: dict[str, float] = {}
    started, cpu = time.perf_counter(), time.process_time()
    from orchestrator import jobs
    from orchestrator.config.scenario import load_scenario
    from orchestrator.fmi import master
    from orchestrator.io.output_folder import OutputFolder

    marks["imports (no matplotlib)"] = time.perf_counter() - started
    marks["imports (no matplotlib) cpu"] = time.process_time() - cpu

    drawn: list = []

    def timed(owner, name: str, key: str) -> None:
        function = getattr(owner, name)

        def wrapper(*args, **kwargs):
            if key.endswith(".png"):
                drawn.append((key, function, args, kwargs))
            began, began_cpu = time.perf_counter(), time.process_time()
            try:
                return function(*args, **kwargs)
            finally:
                marks[key] = marks.get(key, 0.0) + time.perf_counter() - began
                marks[f"{key} cpu"] = marks.get(f"{key} cpu", 0.0) + time.process_time() - began_cpu
                marks[f"{key} calls"] = marks.get(f"{key} calls", 0) + 1

        setattr(owner, name, wrapper)

    timed(master.FmuInstance, "run", "trajectories (FmuInstance.run)")
    timed(jobs, "write_trajectories_csv", "CSV writing")
    timed(jobs, "channel_figure", "channels.png")
    timed(jobs, "flight_figure", "flight.png")
    timed(jobs, "history_figure", "J_history.png")
    timed(jobs, "write_run_report", "report.html")
    timed(jobs, "write_result", "result JSON")
    results = {}
    scenario = load_scenario(EXAMPLE)

    def on_result(summary):
        results.update(printed=time.perf_counter() - began, printed_cpu=time.process_time() - began_cpu,
                       evaluations=summary.get("evaluations"))
        warm, warm_cpu = time.perf_counter(), time.process_time()
        from orchestrator.report.drawing import warm_up
        warm_up()
        marks["matplotlib import + first figure"] = time.perf_counter() - warm
        marks["matplotlib import + first figure cpu"] = time.process_time() - warm_cpu

    with OutputFolder(OUT, True, [str(EXAMPLE)]) as out:
        began, began_cpu = time.perf_counter(), time.process_time()
        jobs.optimize_job(scenario, out, on_result=on_result)
    marks["job up to the printed result"] = results["printed"]
    marks["job up to the printed result cpu"] = results["printed_cpu"]
    marks["evaluations"] = results["evaluations"]
    marks["total in process"] = time.perf_counter() - started
    marks["total in process cpu"] = time.process_time() - cpu
    marks["made ahead"] = drawn_ahead(drawn, OUT.parent / "made_ahead")
    return marks


def drawn_ahead(drawn: list, folder: Path) -> dict:
    """The job's figure calls again (drawn: (name, function, args, kwargs)) on figures made
    ahead, as a figure worker draws them: CPU seconds of the preparation and of each."""
    from orchestrator.report.plots import prepare_run_figures

    folder.mkdir(parents=True, exist_ok=True)
    views = next(args[1] for name, _, args, _ in drawn if name == "channels.png")
    began = time.process_time()
    prepare_run_figures(len(views))
    times = {"prepare": time.process_time() - began}
    for name, function, args, kwargs in drawn:
        began = time.process_time()
        function(folder / name, *args[1:], **kwargs)
        times[name] = time.process_time() - began
    return times


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--inside", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.inside:
        print(json.dumps(inside()))
        return
    OUT.parent.mkdir(parents=True, exist_ok=True)
    command = [str(TRAJMATCH), "optimize", str(EXAMPLE), "-o", str(OUT), "--force", "--quiet"]
    help_s = best_wall([str(TRAJMATCH), "--help"], args.repeats)
    unset = {k: v for k, v in os.environ.items() if k != "TRAJMATCH_DRAW"}
    walls = {draw: best_wall(command, args.repeats, env={**unset, **({"TRAJMATCH_DRAW": draw} if draw else {})})
             for draw in ("", "2", "1", "inline")}
    runs = [json.loads(subprocess.run([sys.executable, __file__, "--inside"], check=True, capture_output=True,
                                      text=True).stdout) for _ in range(args.repeats)]
    marks = min(runs, key=lambda m: m["total in process"])
    print(f"best of {args.repeats} processes each: trajmatch --help {help_s:.3f} s; trajmatch optimize "
          f"(example, every output): {walls['']:.3f} s as the command chooses, {walls['2']:.3f} s with 2 "
          f"figure workers, {walls['1']:.3f} s with 1, {walls['inline']:.3f} s inline (inline / 2 workers: "
          f"{walls['inline'] / walls['2']:.2f}x)")
    total = marks["total in process"]
    print(f"in one interpreter, inline (the best of {args.repeats}), {marks['evaluations']} trajectory "
          "evaluations in the optimisation:")
    print(f"  {'phase':34s} {'wall s':>8s} {'share':>7s} {'CPU s':>8s}")
    for key in PHASES:
        calls = marks.get(f"{key} calls")
        extra = f"  ({calls} calls)" if calls else ""
        print(f"  {key:34s} {marks.get(key, 0.0):8.3f} {100 * marks.get(key, 0.0) / total:6.1f}% "
              f"{marks.get(f'{key} cpu', 0.0):8.3f}{extra}")
    print("(the job's phase includes the trajectories; with workers, matplotlib and the figures run in "
          "the workers)")
    ahead = marks["made ahead"]
    print(f"as a worker draws them: made ahead {ahead['prepare']:.3f} s before the result, then "
          + ", ".join(f"{name} {ahead[name]:.3f} s" for name in ("channels.png", "flight.png", "J_history.png"))
          + " after it")


if __name__ == "__main__":
    main()
