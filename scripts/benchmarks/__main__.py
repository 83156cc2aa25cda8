"""The benchmarks (not tests): one harness (scripts/benchmarks/harness.py), eight suites.

    .venv/bin/python -m scripts.benchmarks SUITE [--repeats N] [--json FILE] [suite options]

  fmu      one example trajectory through each FMU (fmpy's raw calls) and the direct core;
           native against python per step (doStep, getReal, call overhead); memory over
           instantiations; --build: the native FMUs' builds
  loop     a trajectory through the master (compiled and Python loop) against a bare C
           master; two threads at once
  command  `trajmatch --help` and the example `optimize` (figures in a worker, inline,
           --fmu python) as commands; the phases of the example in one interpreter
  studies  the example optimisation (similarity and box-centre starts, serial and
           threads), the robust design, the status on synthetic telemetry, the
           thrust-augmented goals
  engines  the surface and the Monte Carlo on each engine, optimize --robust per
           engine, Dask on 1 and 2 workers against a serial loop
  hosts    the per-step cost of the python FMU in each co-simulation host
  scale    the studies at scale: engines at 1,000 samples, driver memory and first row at
           1e4-1e6 samples, resume, the scheduler's cost per chunk (docs/scale.md)
  composite  issue 31's composite fit (gyro bias, late tags, wild points, two flights) and
           its clean counterparts: trajectories per stage, status, error in CRB; the
           shipped example's and telemetry fit's evaluations

Run from the repository's root. Each suite prints its rows as they come, then one table
(best, median, CPU, ratio to its baseline measured in the same run); --json writes them
with the machine's cores and load. Exit 1 when a check (bit-for-bit equality) fails.
"""

import argparse
import importlib
import sys
from pathlib import Path

from .harness import Bench

SUITES = ("fmu", "loop", "command", "studies", "engines", "hosts", "scale", "composite")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m scripts.benchmarks", description=__doc__.splitlines()[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter,
                                     epilog=__doc__.split("\n\n", 2)[2])
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--repeats", type=int, default=None, help="rounds of each comparison (the suite's default)")
    common.add_argument("--json", type=Path, default=None, help="also write the rows to this file")
    choose = parser.add_subparsers(dest="suite", required=True)
    modules = {}
    for name in SUITES:
        module = modules[name] = importlib.import_module(f".{name}", __package__)
        sub = choose.add_parser(name, parents=[common], help=module.__doc__.splitlines()[0],
                                description=module.__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
        module.add_arguments(sub)
    args = parser.parse_args(argv)
    module = modules[args.suite]
    bench = Bench(args.suite, args.repeats or module.REPEATS)
    module.run(bench, args)
    return bench.finish(args.json)


if __name__ == "__main__":
    sys.exit(main())
