"""Per-step cost of build/RV6DOF.fmu in each co-simulation host, on the example trajectory.

One instance (the target: the FMU's defaults) over the FMU's default experiment (1550
steps of 0.01 s), run by the same host drivers the tests check (tests/fmi/hosts.py), in
turns, microseconds per step:
  step       doStep alone (the outputs read once, after the last step);
  step+read  doStep and reading the 11 states after every step, as the tests do.
fmpy is the baseline. The ecos command-line engine is timed by its own report ("100%
complete, simulated 15.500s in 0.123s": the stepping loop after initialisation, 1 ms
resolution), with its CSV writer (every variable, every step) or --noCsv. Each host's
largest point-wise relative state difference to fmpy making the same doStep calls
(libcosim: on its integer-nanosecond grid; ecos CLI: to fmpy's values printed like the
CSV, with 6 decimals). A host that is not installed is named, not timed.
"""

import re
import shutil
import tempfile
from pathlib import Path

REPEATS = 3
TARGET = {"target": {}}
_ECOS_DONE = re.compile(r"100% complete, simulated ([0-9.]+)s in ([0-9.]+)s")


def add_arguments(parser) -> None:
    pass


def _ecos_cli_seconds(hosts, ecos, ssp: Path, name: str, stop: float, step: float, workdir: Path, csv: bool):
    """The ecos CLI's own stepping time of one run (and its CSV result path)."""
    result, log = hosts.ecos_simulate(ecos, ssp, name, stop, step, workdir, csv=csv)
    done = _ECOS_DONE.search(log)
    if done is None:
        raise hosts.HostFailed(f"no completion line in the ecos log:\n{log[-2000:]}")
    return float(done.group(2)), result


def run(bench, args) -> None:
    import numpy as np

    from orchestrator.builds.products import VEHICLE, ensure
    from orchestrator.fmi.ssp import write_ssp
    from tests.fmi import hosts

    with tempfile.TemporaryDirectory(prefix="trajmatch_hosts_") as tmp:
        workdir = Path(tmp)
        fmu = workdir / "RV6DOF.fmu"
        shutil.copyfile(ensure(VEHICLE).path, fmu)
        step, steps = hosts.example_steps(fmu)
        reference = hosts.fly("fmpy", fmu, TARGET, workdir)
        reference_ns = hosts.fly("fmpy", fmu, TARGET, workdir, time_grid="nanoseconds")
        available, last = {"fmpy": ("fmpy", reference)}, {}
        for label, host, module, ref in (("ecos Python API", "ecos-api", "ecospy", reference),
                                         ("libcosim", "libcosim", "libcosimpy", reference_ns)):
            try:
                hosts.require_module(module)
                available[label] = (host, ref)
            except hosts.HostUnavailable as error:
                bench.note(f"{label}: {str(error).splitlines()[0]}")

        def in_process(label, record):
            host = available[label][0]
            done = last[(label, record)] = hosts.fly(host, fmu, TARGET, workdir, record=record)
            return done["step_seconds"] / done["timed_steps"]

        cases = {}
        for record, what in ((False, "step"), (True, "step+read")):
            cases.update({f"{label}: {what}": (lambda la=label, r=record: in_process(la, r)) for label in available})
        try:
            ssp = workdir / "target.ssp"
            name = write_ssp(ssp, fmu, {"target": {"m": hosts.FULL_WEIGHT["m"]}}, start_time=0.0,
                             stop_time=steps * step, step_size=step)
            ecos = hosts.ecos_executable()

            def cli(csv: bool):
                seconds, result = _ecos_cli_seconds(hosts, ecos, ssp, name, steps * step, step, workdir, csv)
                last[("ecos CLI", csv)] = result
                return seconds / steps

            cli(False)                  # it runs here, or it is named below
            cases["ecos CLI (--noCsv): step"] = lambda: cli(False)
            cases["ecos CLI (CSV, every variable): step+read"] = lambda: cli(True)
        except (hosts.HostUnavailable, hosts.HostFailed) as error:
            bench.note(f"ecos CLI: {str(error).splitlines()[0]}")
        bench.compare(cases, unit="us/step", scale=1e6)
        for label, (_host, ref) in available.items():
            if label != "fmpy":
                worst = hosts.compare(ref, last[(label, True)], steps)["target"]
                bench.value(f"{label}: max relative difference to fmpy", worst, "")
        if ("ecos CLI", True) in last:
            _, columns = hosts.read_ecos_csv(last[("ecos CLI", True)])
            printed = np.array([[float("%f" % v) for v in row] for row in reference["outputs"]["target"]])
            got = np.array([[float(columns["target"][s][n]) for s in hosts.STATES] for n in range(steps + 1)])
            bench.value("ecos CLI (CSV): max relative difference to fmpy (6 decimals)",
                        float(hosts.relative_difference(printed, got).max()), "")
