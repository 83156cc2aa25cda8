"""Benchmark: the example's robust design, N dispersed cases per design on W workers.

Runs `trajmatch optimize models/scenarios/example.yaml --robust N --workers W`
(process pool) and prints the wall time of the robust stage, its trajectories,
and the nominal and robust optima side by side (nominal J, mean and 95th
percentile J, P(epsilon <= tolerance) on fresh cases). Also the cost of the
identifiability report in trajectories (goal: <= 2 n + 1).

    .venv/bin/python scripts/benchmark_robust.py [--samples 32] [--workers 2] [--check 200] [--fmu PATH]
"""

import argparse
import dataclasses
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from orchestrator.config.scenario import load_scenario  # noqa: E402
from orchestrator.io.output_folder import OutputFolder  # noqa: E402
from orchestrator.jobs import optimize_job  # noqa: E402
from orchestrator.report.identifiability import robust_report  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--samples", type=int, default=32)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--check", type=int, default=None, help="fresh cases of the comparison")
    parser.add_argument("--k", type=float, default=0.0)
    parser.add_argument("--fmu", default=None, help="another FMU (e.g. build/RV6DOF_native.fmu)")
    args = parser.parse_args()
    scenario = load_scenario(ROOT / "models" / "scenarios" / "example.yaml")
    if args.fmu:
        scenario = dataclasses.replace(scenario, fmu=Path(args.fmu).resolve())
    started = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp, OutputFolder(Path(tmp) / "robust") as out:
        summary = optimize_job(scenario, out, workers=args.workers, robust=args.samples, robust_k=args.k,
                               robust_check=args.check)
    total = time.perf_counter() - started
    robust, report = summary["robust"], summary["identifiability"]
    n = len(report["free"])
    print(f"FMU: {scenario.fmu.name}; {args.workers} workers (process pool)")
    print(f"identifiability report: {report['trajectories_flown']} extra trajectories (n = {n}: 2n + 1 = {2 * n + 1})")
    print(f"robust stage: N = {args.samples}, {robust['iterations']} iterations, {robust['trajectories']} "
          f"trajectories, {robust['wall_time_s']:.1f} s "
          f"({robust['trajectories'] / robust['wall_time_s']:.1f} trajectories/s)")
    print(f"whole optimize (nominal, report, fallback, robust, comparison): {total:.1f} s")
    print(robust_report(robust))


if __name__ == "__main__":
    main()
