"""Benchmark the example optimisation (not a test).

From the similarity guess and from the box centre, serially and on --workers threads:
wall time, trajectory evaluations, SLSQP iterations, final J and where it ends, and the
wall time during which at least one trajectory was being flown (the optimisation's
trajectories; on threads several overlap, so it is less than their sum, also printed).
The threads' result must equal the serial one to the last bit; the script checks it.

    .venv/bin/python scripts/benchmark_optimize.py [--workers 2] [--repeats 3]
"""

import argparse
import threading
import time
from pathlib import Path

import orchestrator  # noqa: F401  (first: one BLAS thread, as in the command)

# isort: split

import numpy as np

from orchestrator.config.scenario import load_scenario
from orchestrator.engines import make_engine
from orchestrator.fmi import master
from orchestrator.jobs import scenario_fmu
from orchestrator.matching.cases import CaseEvaluator
from orchestrator.matching.design_space import DesignSpace
from orchestrator.matching.optimize import optimise, solver_options
from orchestrator.matching.similarity import guess_for

EXAMPLE = Path(__file__).resolve().parents[1] / "models" / "scenarios" / "example.yaml"


class FlightClock:
    """Wraps FmuInstance.run to record each trajectory's (start, end) wall times."""

    def __init__(self):
        self.spans: list[tuple[float, float]] = []
        self._lock = threading.Lock()
        run = master.FmuInstance.run

        def timed(instance, *args, **kwargs):
            began = time.perf_counter()
            try:
                return run(instance, *args, **kwargs)
            finally:
                with self._lock:
                    self.spans.append((began, time.perf_counter()))

        master.FmuInstance.run = timed

    def busy(self) -> float:
        """Seconds during which at least one trajectory was being flown (union of the spans)."""
        total, end = 0.0, float("-inf")
        for a, b in sorted(self.spans):
            total += max(0.0, b - max(a, end))
            end = max(end, b)
        return total


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--repeats", type=int, default=3, help="runs of each case; the fastest is shown")
    args = parser.parse_args()
    scenario = load_scenario(EXAMPLE)
    fmu = scenario_fmu(scenario)
    space = DesignSpace.for_scenario(scenario)
    clock = FlightClock()
    with CaseEvaluator(scenario, fmu) as evaluator:
        guess = guess_for(scenario, evaluator, space)
        starts = {"similarity guess": guess.design,
                  "box centre": space.to_design(np.full(len(space.free), 0.5))}
        print(f"{'start':18s} {'engine':>10s} {'wall s':>7s} {'flying s':>8s} {'sum s':>6s} {'evals':>6s} "
              f"{'iters':>6s} {'J final':>20s}  end point / active")
        for label, design in starts.items():
            serial = None
            for kind, workers in (("serial", 1), ("threads", args.workers)):
                engine = make_engine(kind, scenario, fmu, workers=workers, evaluator=evaluator)
                try:
                    engine.map([guess.design] * workers)     # the threads' instances made
                    runs = []
                    for _ in range(args.repeats):
                        clock.spans.clear()
                        began = time.perf_counter()
                        result = optimise(space, engine, [(label, design)], **solver_options(scenario.optimization))
                        runs.append((time.perf_counter() - began, clock.busy(),
                                     sum(b - a for a, b in clock.spans), result))
                finally:
                    engine.close()
                wall, busy, total, result = min(runs, key=lambda r: r[0])
                best = result.best
                if serial is None:
                    serial = best
                elif (best.J, best.design) != (serial.J, serial.design):
                    raise SystemExit(f"{label}: the threads' optimum differs from the serial one")
                where = ", ".join(f"{k}={best.design[k]:.4f}" for k in ("m", "x_cm", "Ixx", "I"))
                print(f"{label:18s} {f'{kind} x{workers}':>10s} {wall:7.3f} {busy:8.3f} {total:6.3f} "
                      f"{result.evaluations:6d} {best.iterations:6d} {best.J!r:>20s}  {where} / "
                      f"{', '.join(best.active) or '-'}")


if __name__ == "__main__":
    main()
