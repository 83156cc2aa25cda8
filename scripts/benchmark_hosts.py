"""Per-step cost of build/RV6DOF.fmu in each co-simulation host, on the example trajectory.

One instance (the target: the FMU's defaults) over the FMU's default experiment
(1550 steps of 0.01 s), run by the same host drivers the tests check
(tests/fmi/). Columns, best of --repeats runs, microseconds per step:
  step       doStep alone (the outputs read once, after the last step);
  step+read  doStep and reading the 11 states after every step, as the tests do.
The ecos command-line engine is timed by its own report ("100% complete,
simulated 15.500s in 0.123s": the stepping loop after initialisation, 1 ms
resolution), with its CSV writer (every variable, every step) or --noCsv.
The last column is the largest point-wise relative state difference to fmpy
making the same doStep calls (libcosim: on its integer-nanosecond grid; ecos
CLI: to fmpy's values printed like the CSV, with 6 decimals).

Usage: .venv/bin/python scripts/benchmark_hosts.py [--repeats 3]
"""

import argparse
import re
import shutil
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from orchestrator.builds.products import VEHICLE, ensure  # noqa: E402
from orchestrator.fmi.ssp import write_ssp  # noqa: E402
from tests.fmi import hosts  # noqa: E402

TARGET = {"target": {}}
_ECOS_DONE = re.compile(r"100% complete, simulated ([0-9.]+)s in ([0-9.]+)s")


def _in_process(host, fmu, workdir, steps, repeats, reference, **extra):
    """(s/step alone, s/step with reads, max relative difference to reference)."""
    def per_step(run):
        return run["step_seconds"] / run["timed_steps"]

    alone = min(per_step(hosts.fly(host, fmu, TARGET, workdir, record=False, **extra))
                for _ in range(repeats))
    runs = [hosts.fly(host, fmu, TARGET, workdir, **extra) for _ in range(repeats)]
    worst = hosts.compare(reference, runs[0], steps)["target"]
    return alone, min(per_step(run) for run in runs), worst


def _ecos_cli(ecos, fmu, workdir, step, steps, repeats, reference, *, csv):
    """(s/step, max relative difference of the CSV to fmpy printed with 6 decimals, or None)."""
    import numpy as np

    ssp = workdir / "target.ssp"
    name = write_ssp(ssp, fmu, {"target": {"m": hosts.FULL_WEIGHT["m"]}}, start_time=0.0,
                     stop_time=steps * step, step_size=step)
    best = float("inf")
    for _ in range(repeats):
        result, log = hosts.ecos_simulate(ecos, ssp, name, steps * step, step, workdir, csv=csv)
        done = _ECOS_DONE.search(log)
        if done is None:
            raise hosts.HostFailed(f"no completion line in the ecos log:\n{log[-2000:]}")
        best = min(best, float(done.group(2)))
    if not csv:
        return best / steps, None
    _, columns = hosts.read_ecos_csv(result)
    printed = np.array([[float("%f" % v) for v in row] for row in reference["outputs"]["target"]])
    got = np.array([[float(columns["target"][s][n]) for s in hosts.STATES] for n in range(steps + 1)])
    return best / steps, float(hosts.relative_difference(printed, got).max())


def benchmark(repeats: int) -> list[tuple]:
    """Rows (host, s/step alone or None, s/step with reads or None, max rel. difference or None, note)."""
    rows = []
    with tempfile.TemporaryDirectory(prefix="trajmatch_hosts_") as tmp:
        workdir = Path(tmp)
        fmu = workdir / "RV6DOF.fmu"
        shutil.copyfile(ensure(VEHICLE).path, fmu)
        step, steps = hosts.example_steps(fmu)
        reference = hosts.fly("fmpy", fmu, TARGET, workdir)
        reference_ns = hosts.fly("fmpy", fmu, TARGET, workdir, time_grid="nanoseconds")
        rows.append(("fmpy", *_in_process("fmpy", fmu, workdir, steps, repeats, reference),
                     "reference"))
        for label, host, module, ref in (("ecos Python API", "ecos-api", "ecospy", reference),
                                         ("libcosim", "libcosim", "libcosimpy", reference_ns)):
            try:
                hosts.require_module(module)
                rows.append((label, *_in_process(host, fmu, workdir, steps, repeats, ref), ""))
            except (hosts.HostUnavailable, hosts.HostFailed) as error:
                rows.append((label, None, None, None, str(error).splitlines()[0]))
        for csv in (True, False):
            label = "ecos CLI (CSV)" if csv else "ecos CLI (--noCsv)"
            try:
                cost, worst = _ecos_cli(hosts.ecos_executable(), fmu, workdir, step, steps, repeats,
                                        reference, csv=csv)
                rows.append((label, cost if not csv else None, cost if csv else None, worst,
                             "writes every variable" if csv else ""))
            except (hosts.HostUnavailable, hosts.HostFailed) as error:
                rows.append((label, None, None, None, str(error).splitlines()[0]))
    return rows


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3, help="runs per host; the best is kept")
    args = parser.parse_args(argv)
    if args.repeats < 1:
        parser.error(f"--repeats {args.repeats} must be >= 1")
    rows = benchmark(args.repeats)

    def us(seconds):
        return "-" if seconds is None else f"{seconds * 1e6:.1f}"

    print(f"{'host':<20} {'step us':>9} {'step+read us':>13} {'max rel. diff':>14}  note")
    for label, alone, recorded, worst, note in rows:
        worst_text = "-" if worst is None else f"{worst:.1e}"
        print(f"{label:<20} {us(alone):>9} {us(recorded):>13} {worst_text:>14}  {note}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
