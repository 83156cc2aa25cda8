"""Profile the direct physics core on the benchmark trajectory (not a test).

Flies the example trajectory of scripts/benchmarks/fmu.py (400,000 -> 245,000 ft,
0.01 s steps) with rv6dof.simulation.fly and prints the best time per step,
the time per call of the hot functions on one mid-flight state, and the final
state. --save FILE writes the final state as JSON; --compare FILE prints its
relative difference from a saved one per state (a refactor of the hot path
should change it at round-off level only; Y, a ~0.2 m drift after ~100 km,
moves by ~1e-12 relative for a 1-ulp change of the start state). --cprofile
adds a cProfile listing.

    .venv/bin/python scripts/profile_core.py [--repeats 5] [--save F | --compare F] [--cprofile]
"""

import argparse
import json
import time
import timeit
from pathlib import Path

from orchestrator.paths import ATMOSPHERE_TABLE, DEFAULT_AERO_DATABASE
from rv6dof.assembly import assemble
from rv6dof.dynamics import state_derivative
from rv6dof.frames import STATE_NAMES
from rv6dof.integrator import advance, rk4_step
from rv6dof.observations import observe
from rv6dof.simulation import fly

STEP = 0.01
FLOOR_M = 245_000 * 0.3048


def benchmark_case():
    """(model, initial state) of the benchmark trajectory."""
    return assemble({"aero_database": str(DEFAULT_AERO_DATABASE)}, ATMOSPHERE_TABLE.parent)


def per_call_us(function, *args, number: int = 20000) -> float:
    """Best of 5 timings of function(*args), microseconds per call."""
    return min(timeit.repeat(lambda: function(*args), number=number, repeat=5)) / number * 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--save", type=Path, help="write the final state to this JSON file")
    parser.add_argument("--compare", type=Path, help="compare the final state with this JSON file")
    parser.add_argument("--cprofile", action="store_true", help="print a cProfile listing")
    args = parser.parse_args()

    model, state0 = benchmark_case()
    times = []
    for _ in range(args.repeats):
        start = time.perf_counter()
        flight = fly(state0, model, step=STEP, stop_altitude=FLOOR_M)
        times.append(time.perf_counter() - start)
    steps = len(flight.times) - 1
    final = flight.states[-1]
    print(f"trajectory: {steps} steps, best {min(times) * 1e3:.1f} ms, "
          f"{min(times) / steps * 1e6:.1f} us/step (stop reason: {flight.stop_reason})")

    mid = flight.states[steps // 2]
    print(f"  state_derivative {per_call_us(state_derivative, mid, model):7.2f} us/call")
    print(f"  rk4_step         {per_call_us(rk4_step, mid, STEP, model):7.2f} us/call")
    print(f"  advance          {per_call_us(advance, mid, STEP, STEP, model):7.2f} us/call")
    print(f"  observe          {per_call_us(observe, mid, model):7.2f} us/call")
    print("final state:", ", ".join(repr(x) for x in final))

    if args.save:
        args.save.write_text(json.dumps({"steps": steps, "final": list(final)}))
    if args.compare:
        saved = json.loads(args.compare.read_text())
        print(f"vs {args.compare}: steps {steps} (saved {saved['steps']}); relative difference per state:")
        print("  " + ", ".join(f"{name} {abs(a - b) / max(abs(b), 1e-300):.1e}"
                               for name, a, b in zip(STATE_NAMES, final, saved["final"], strict=False)))
    if args.cprofile:
        import cProfile
        import pstats

        profiler = cProfile.Profile()
        profiler.runcall(fly, state0, model, step=STEP, stop_altitude=FLOOR_M)
        pstats.Stats(profiler).sort_stats("tottime").print_stats(12)


if __name__ == "__main__":
    main()
