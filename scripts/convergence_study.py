"""Error against cost of fixed-step RK4 on the example (direct core, no FMI).

    .venv/bin/python scripts/convergence_study.py [--repeats 3]

Flies the example's full-weight vehicle from 400,000 ft for 15.36 s with one
RK4 step per communication step of h = 0.16 ... 0.005 s, compares every
0.16 s against a converged run (h / 64 substeps of the finest grid), and
prints per h: the largest error over the states relative to each state's
range, the error ratio to the previous h (1/16 = 0.0625 for fourth order),
the RK4 steps and the wall time per trajectory. The FMU's default max_step
is the largest h whose error stays below 1e-7.
"""

import argparse
import time
from pathlib import Path

import numpy as np

from rv6dof.assembly import assemble
from rv6dof.simulation import fly

ROOT = Path(__file__).resolve().parents[1]
GRID, DURATION, TOLERANCE = 0.16, 15.36, 1e-7


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3, help="timing repeats (fastest is kept)")
    args = parser.parse_args()
    values = {"aero_database": str(ROOT / "models" / "aero" / "example_sphere_cone.json"),
              "q0": 0.02, "r0": 0.01}
    model, state0 = assemble(values, ROOT / "models" / "atmosphere")
    every = round(GRID / 0.005)

    def flown(step, max_step):
        n = round(DURATION / step)
        return np.array(fly(state0, model, step=step, max_step=max_step, n_steps=n).states)

    reference = flown(0.005, 0.005 / 64)[::every]
    scale = np.ptp(reference, axis=0)
    print(f"{'h (s)':>8} {'error/range':>12} {'ratio':>7} {'RK4 steps':>10} {'ms/trajectory':>14}")
    previous = None
    for k in range(6):
        h = GRID / 2**k
        best = float("inf")
        for _ in range(args.repeats):
            start = time.perf_counter()
            states = flown(h, h)
            best = min(best, time.perf_counter() - start)
        error = float(np.max(np.abs(states[::round(GRID / h)] - reference) / scale))
        ratio = f"{error / previous:.4f}" if previous else ""
        flag = "  <= 1e-7" if error <= TOLERANCE else ""
        print(f"{h:8.4f} {error:12.3e} {ratio:>7} {round(DURATION / h):10d} {best * 1e3:14.1f}{flag}")
        previous = error


if __name__ == "__main__":
    main()
