"""Benchmark the Dask engine on a performance surface (not a test).

The example scenario's surface (default 41 x 41 over Ixx, I; no cuts) flown
three ways: a plain serial loop in this process (Evaluator.evaluate, nothing
written), then `surface_job` on a local Dask cluster of 1 and of 2 workers
(the real command: streaming rows to disk). Reports per point:
  - the compute phase (first submission to last result; cluster start-up and
    plots excluded, stated apart);
  - the speed-up of 2 workers over 1 (goal >= 1.7 on a 2-core machine);
  - the engine's per-point overhead: 1 Dask worker against the serial loop
    (goal < 10 %), in wall time and in CPU time (the worker's plus the
    command's own process: client, scheduler, CSV writing).
Also checks that every Dask row equals the serial loop's scores bit for bit.
Wall times include whatever else runs on the machine (on a shared virtual
machine, time stolen by other tenants): the CPU figures tell engine overhead
from contention, and --repeats keeps the fastest of several runs.

    .venv/bin/python scripts/benchmark_scale.py [--grid 41x41] [--repeats 1] [--json out.json]
"""

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

from orchestrator.config.scenario import load_scenario
from orchestrator.engines import EngineChoice
from orchestrator.io.run_folder import read_points
from orchestrator.jobs import scenario_fmu
from orchestrator.matching.evaluation import Evaluator
from orchestrator.studies.surface import parse_grid, plan_surface, surface_job

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "models" / "scenarios" / "example.yaml"


def cpu_seconds() -> float:
    times = os.times()
    return times.user + times.system


def serial_loop(scenario, fmu, designs) -> tuple[float, float, list]:
    """(wall s, CPU s, evaluations) of a plain loop in this process."""
    with Evaluator(scenario, fmu) as evaluator:
        started, cpu = time.perf_counter(), cpu_seconds()
        evaluations = [evaluator.evaluate(d) for d in designs]
        return time.perf_counter() - started, cpu_seconds() - cpu, evaluations


def dask_run(scenario, plan, workers: int, out: Path) -> dict:
    marks = {}

    def on_start(engine, _counts):
        marks["engine"] = engine
        marks["workers_cpu"] = engine.client.run(cpu_seconds)
        marks["start"], marks["cpu"] = time.perf_counter(), cpu_seconds()

    def on_point(_key, _result, counts):
        marks["last"], marks["cpu_last"] = time.perf_counter(), cpu_seconds()
        if counts.computed == counts.total:
            after = marks["engine"].client.run(cpu_seconds)
            marks["workers_cpu_s"] = sum(after[w] - marks["workers_cpu"].get(w, 0.0) for w in after)

    began = time.perf_counter()
    summary = surface_job(scenario, plan, out, engine=EngineChoice("dask", workers=workers),
                          force=True, on_start=on_start, on_point=on_point)
    total = time.perf_counter() - began
    return {"workers": workers, "compute_s": marks["last"] - marks["start"], "total_s": total,
            "startup_s": marks["start"] - began, "client_cpu_s": marks["cpu_last"] - marks["cpu"],
            "workers_cpu_s": marks["workers_cpu_s"],
            "ok": summary["ok"], "rows": read_points(out)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--grid", default="41x41")
    parser.add_argument("--repeats", type=int, default=1,
                        help="runs of each configuration; the fastest counts (noisy machines)")
    parser.add_argument("--json", help="also write the figures to this file")
    args = parser.parse_args()
    scenario = load_scenario(SCENARIO)
    fmu = scenario_fmu(scenario)
    plan = plan_surface(scenario, grid=parse_grid(args.grid), cut_points=0)
    n = len(plan.points)
    designs = [p.design for p in plan.points]
    serial = [serial_loop(scenario, fmu, designs) for _ in range(args.repeats)]
    serial_s, serial_cpu_s, evaluations = min(serial, key=lambda r: r[0])
    print(f"{n} points; serial loop: {serial_s:.1f} s ({1e3 * serial_s / n:.1f} ms/point, "
          f"CPU {1e3 * serial_cpu_s / n:.1f} ms/point)", flush=True)
    runs = {}
    with tempfile.TemporaryDirectory(prefix="trajmatch-bench-") as work:
        for workers in (1, 2):
            tries = [dask_run(scenario, plan, workers, Path(work) / f"w{workers}")
                     for _ in range(args.repeats)]
            run = runs[workers] = min(tries, key=lambda r: r["compute_s"])
            print(f"dask {workers} worker(s): compute {run['compute_s']:.1f} s "
                  f"({1e3 * run['compute_s'] / n:.1f} ms/point), start-up {run['startup_s']:.1f} s, "
                  f"total {run['total_s']:.1f} s; CPU per point: workers "
                  f"{1e3 * run['workers_cpu_s'] / n:.1f} ms, "
                  f"this process {1e3 * run['client_cpu_s'] / n:.2f} ms",
                  flush=True)
    identical = all(
        all(row["J"] == repr(e.J) and row["epsilon"] == repr(e.epsilon)
            for p, e in zip(plan.points, evaluations, strict=False) for row in [run["rows"][p.key]])
        for run in runs.values())
    speedup = runs[1]["compute_s"] / runs[2]["compute_s"]
    overhead = runs[1]["compute_s"] / serial_s - 1
    cpu_overhead = (runs[1]["workers_cpu_s"] + runs[1]["client_cpu_s"]) / serial_cpu_s - 1
    figures = {"points": n, "serial_loop_s": serial_s, "serial_loop_cpu_s": serial_cpu_s,
               **{f"dask_{w}_{k}": v for w, r in runs.items() for k, v in r.items() if k != "rows"},
               "speedup_2_vs_1": speedup,
               "speedup_2_vs_1_total": runs[1]["total_s"] / runs[2]["total_s"],
               "speedup_2_vs_serial_loop": serial_s / runs[2]["compute_s"],
               "overhead_1_worker_vs_serial": overhead, "cpu_overhead_1_worker_vs_serial": cpu_overhead,
               "client_cpu_ms_per_point": 1e3 * runs[1]["client_cpu_s"] / n,
               "bit_identical_to_serial": identical}
    print(f"speed-up 2 vs 1 workers: {speedup:.2f}x (compute phase; "
          f"{figures['speedup_2_vs_1_total']:.2f}x including start-up and plots; "
          f"{figures['speedup_2_vs_serial_loop']:.2f}x against the serial loop)")
    print(f"per-point overhead, 1 Dask worker vs serial loop: {100 * overhead:+.1f} % wall, "
          f"{100 * cpu_overhead:+.1f} % CPU (workers and this process)")
    print(f"rows identical to the serial loop: {identical}")
    if args.json:
        Path(args.json).write_text(json.dumps(figures, indent=2) + "\n")


if __name__ == "__main__":
    main()
