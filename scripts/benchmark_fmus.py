"""The native and the python FMU side by side on the orchestrator's workloads, in one run.

    .venv/bin/python scripts/benchmark_fmus.py [--skip-python-studies]

Times, for each FMU (`--fmu native|python` on the CLI, everything else equal):
one example trajectory through the project's master (best of several, with
the per-step cost), the example optimisation (`trajmatch optimize`), a 41x41
performance surface on 2 Dask workers, and 1,000 Monte Carlo samples on 2
workers. Prints a table with the ratio python / native. Outputs go to
runs/benchmark/ (replaced).
"""

import argparse
import subprocess
import sys
import time
from pathlib import Path

from orchestrator.builds.prepare import prepare_fmu
from orchestrator.config.scenario import load_scenario
from orchestrator.fmi.master import FmuSession
from orchestrator.matching.evaluation import CANDIDATE_CHANNELS
from orchestrator.paths import FMU_KINDS

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "models" / "scenarios" / "example.yaml"
OUT = ROOT / "runs" / "benchmark"
STEPS = 1559


def trajectory_seconds(kind: str, repeats: int) -> float:
    """Best wall time of one example target trajectory through FmuInstance.run (s)."""
    scenario = load_scenario(EXAMPLE)
    fmu = prepare_fmu(FMU_KINDS[kind], EXAMPLE.name)
    with FmuSession(fmu, ("a",)) as session:
        instance = session.instances["a"]
        parameters = scenario.fmu_parameters("target")
        best = float("inf")
        for _ in range(repeats):
            start = time.perf_counter()
            outcome = instance.run(parameters, CANDIDATE_CHANNELS, scenario.experiment.step, n_steps=STEPS)
            best = min(best, time.perf_counter() - start)
        assert outcome.ok, outcome.message
    return best


def command_seconds(*args: str) -> float:
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "orchestrator.cli.app", *args], check=True, cwd=ROOT,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--skip-python-studies", action="store_true",
                        help="time the surface and Monte Carlo for the native FMU only")
    args = parser.parse_args()
    rows = {}
    for kind in ("native", "python"):
        out = OUT / kind
        trajectory = trajectory_seconds(kind, 9 if kind == "native" else 3)
        rows.setdefault("one trajectory (ms)", {})[kind] = trajectory * 1e3
        rows.setdefault("per step through the master (us)", {})[kind] = trajectory / STEPS * 1e6
        rows.setdefault("example optimisation (s)", {})[kind] = command_seconds(
            "optimize", str(EXAMPLE), "--fmu", kind, "-o", str(out / "optimize"), "--force", "--quiet")
        if kind == "python" and args.skip_python_studies:
            continue
        rows.setdefault("41x41 surface, 2 workers (s)", {})[kind] = command_seconds(
            "surface", str(EXAMPLE), "--fmu", kind, "-o", str(out / "surface"), "--force", "--quiet",
            "--grid", "41x41", "--workers", "2")
        rows.setdefault("1,000 Monte Carlo samples, 2 workers (s)", {})[kind] = command_seconds(
            "robustness", str(EXAMPLE), "--fmu", kind, "-o", str(out / "robustness"), "--force", "--quiet",
            "--samples", "1000", "--seed", "1", "--workers", "2")
    print("| workload | native | python | python / native |\n|---|---|---|---|")
    for label, values in rows.items():
        native, python = values["native"], values.get("python")
        ratio = f"{python / native:.1f}" if python else "-"
        print(f"| {label} | {native:.3g} | {python:.3g} | {ratio} |" if python else
              f"| {label} | {native:.3g} | - | - |")


if __name__ == "__main__":
    main()
