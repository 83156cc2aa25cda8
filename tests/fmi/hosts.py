"""The third-party FMI hosts as tests/fmi/ and scripts/benchmarks/hosts.py run them.

Every host runs in a subprocess, so a native crash cannot take the caller down:
fmpy, the ecos Python API and libcosim through tests/fmi/drive.py in a fresh
interpreter, the ecos command-line engine as its own executable. No pytest here.
"""

import csv
import json
import os
import shlex
import shutil
import signal
import stat
import subprocess
import sys
import sysconfig
import zipfile
from importlib.util import find_spec
from pathlib import Path
from xml.etree import ElementTree

ROOT = Path(__file__).resolve().parents[2]
DRIVE = Path(__file__).with_name("drive.py")
STATES = ("X", "Y", "Z", "psi", "theta", "u", "v", "w", "p_bar", "q", "r")
FULL_WEIGHT = {"m": 149.96, "x_cm": 0.0, "Ixx": 2.56, "I": 22.477}
"""The FMU's defaults (Table 1): the target flies with no parameter set at all."""
CANDIDATE = {"m": 14.996, "x_cm": -0.05, "Ixx": 0.6, "I": 5.2, "q0": 0.02, "r0": 0.01}
"""A lightweight candidate differing in mass properties and initial rates from the defaults."""
EXAMPLE = {"target": {}, "candidate": CANDIDATE}
REL_TOL = 1e-9


class HostUnavailable(RuntimeError):
    """A host (or what it needs from the system) is not installed; the message says what."""


class HostFailed(RuntimeError):
    """A host ran but failed; the message carries its exit status and output."""


def default_experiment(fmu: Path) -> tuple[float, float, float]:
    """(start, stop, step) in s from the FMU's DefaultExperiment."""
    with zipfile.ZipFile(fmu) as archive:
        root = ElementTree.fromstring(archive.read("modelDescription.xml"))
    experiment = root.find("DefaultExperiment")
    return tuple(float(experiment.get(key)) for key in ("startTime", "stopTime", "stepSize"))


def example_steps(fmu: Path) -> tuple[float, int]:
    """(step size, number of steps) of the default experiment, which starts at 0."""
    start, stop, step = default_experiment(fmu)
    if start != 0.0:
        raise ValueError(f"{fmu}: DefaultExperiment startTime = {start!r}, the drivers start at 0")
    return step, round((stop - start) / step)


def _clean_env(workdir: Path) -> dict[str, str]:
    """The caller's environment without PYTHONPATH; host temporary files go to workdir."""
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "LD_PRELOAD")}
    env["TMPDIR"] = str(workdir)     # ecos leaves its unzipped FMUs behind in TMPDIR
    return env


def require_module(module: str) -> None:
    """Raise HostUnavailable unless a fresh interpreter can import `module`."""
    if find_spec(module) is None:
        raise HostUnavailable(f"Python package {module!r} is not installed (pip install -e '.[hosts]')")
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    done = subprocess.run([sys.executable, "-c", f"import {module}"], capture_output=True, text=True,
                          timeout=120, env=env)
    if done.returncode != 0:
        last = (done.stderr.strip().splitlines() or ["no message"])[-1]
        raise HostUnavailable(f"import {module} fails: {last}")


def require_program(program: str, package: str) -> None:
    """Raise HostUnavailable unless `program` is on PATH (ecos runs `unzip` to extract FMUs)."""
    if shutil.which(program) is None:
        raise HostUnavailable(f"program {program!r} not found (apt-get install -y {package})")


def native_python_env() -> dict[str, str]:
    """LD_PRELOAD and PYTHONPATH a native (C/C++) host needs to run the pythonfmu slave.

    The FMU bundles no Python: its binary needs this interpreter's libpython
    loaded, and numpy/scipy on the path (docs/interop.md, "What the host needs").
    """
    libpython = Path(sysconfig.get_config_var("LIBDIR")) / sysconfig.get_config_var("INSTSONAME")
    if not libpython.is_file():
        shared = sysconfig.get_config_var("Py_ENABLE_SHARED")
        raise HostUnavailable(f"{libpython} not found (Py_ENABLE_SHARED={shared}): a native host "
                              f"needs the shared libpython of {sys.executable}")
    paths = dict.fromkeys(sysconfig.get_paths()[key] for key in ("purelib", "platlib"))
    return {"LD_PRELOAD": str(libpython), "PYTHONPATH": os.pathsep.join(paths)}


def ecos_executable() -> Path:
    """The ecos command-line engine shipped in ecospy, made executable if pip left it not."""
    spec = find_spec("ecospy")
    if spec is None:
        raise HostUnavailable("Python package 'ecospy' is not installed (pip install -e '.[hosts]')")
    binaries = Path(spec.origin).parent / "binaries"
    ecos = binaries / "ecos"
    if not ecos.is_file():
        raise HostUnavailable(f"ecospy has no Linux engine at {ecos}")
    for program in (ecos, binaries / "proxyfmu"):      # the wheel installs them without +x
        if program.is_file() and not os.access(program, os.X_OK):
            program.chmod(program.stat().st_mode | stat.S_IXUSR | stat.S_IXGRP | stat.S_IXOTH)
    done = subprocess.run([str(ecos), "--version"], capture_output=True, text=True, timeout=60)
    if done.returncode != 0:      # e.g. "libtbb.so.12: cannot open shared object file"
        raise HostUnavailable(f"{ecos} --version: {(done.stderr or done.stdout).strip()}")
    return ecos


def _describe(done: subprocess.CompletedProcess) -> str:
    status = done.returncode
    if status < 0:
        status = f"{status} ({signal.Signals(-status).name})"
    return f"exit status {status}\nstdout:\n{done.stdout[-3000:]}\nstderr:\n{done.stderr[-3000:]}"


def run_drive(program: dict, workdir: Path) -> dict:
    """Run tests/fmi/drive.py on `program` in a fresh interpreter; its JSON report."""
    done = subprocess.run([sys.executable, str(DRIVE)], input=json.dumps(program), capture_output=True,
                          text=True, timeout=900, env=_clean_env(workdir), cwd=str(workdir))
    if done.returncode != 0:
        raise HostFailed(f"drive.py {program['host']}: {_describe(done)}")
    return json.loads(done.stdout)


def fly(host: str, fmu: Path, components: dict, workdir: Path, steps: int | None = None,
        **extra) -> dict:
    """The example experiment (or `steps` steps of it) in one in-process host, via drive.py."""
    step, n = example_steps(fmu)
    program = {"host": host, "fmu": str(fmu), "components": components, "step_size": step,
               "steps": n if steps is None else steps, "outputs": list(STATES), **extra}
    return run_drive(program, workdir)


def ecos_simulate_command(ecos: Path, ssp: Path, parameter_set: str | None, stop_time: float,
                          step_size: float, *, csv: bool = True) -> list[str]:
    """`ecos simulate` on an SSP archive with its parameter set (docs/interop.md shows this).

    Without --parameterSet ecos silently ignores the archive's parameter bindings.
    """
    command = [str(ecos), "simulate", "--path", str(ssp)]
    if parameter_set is not None:
        command += ["--parameterSet", parameter_set]
    command += ["--stopTime", repr(stop_time), "--stepSize", repr(step_size)]
    return command if csv else command + ["--noCsv"]


def ecos_simulate(ecos: Path, ssp: Path, parameter_set: str | None, stop_time: float,
                  step_size: float, workdir: Path, *, csv: bool = True) -> tuple[Path, str]:
    """Run the ecos engine in `workdir`: (the CSV it writes there, <ssp stem>.csv; its log).

    ecos 0.7.2 crashes with SIGFPE when stopTime/stepSize < 10 (its progress
    report divides by a tenth of the step count). A warning (e.g. a bound
    parameter the FMU does not have) is a failure: ecos would go on without it.
    """
    command = ecos_simulate_command(ecos, ssp, parameter_set, stop_time, step_size, csv=csv)
    env = {**_clean_env(workdir), **native_python_env()}
    done = subprocess.run(command, capture_output=True, text=True, timeout=900, env=env, cwd=str(workdir))
    if done.returncode != 0 or "[warning]" in done.stdout or "[error]" in done.stdout:
        raise HostFailed(f"{shlex.join(command)}: {_describe(done)}")
    return workdir / f"{Path(ssp).stem}.csv", done.stdout


def read_ecos_csv(path: Path) -> tuple[list[int], dict[str, dict[str, list[str]]]]:
    """(iterations, {component: {variable: [text per row]}}) of an ecos result CSV.

    One file for the whole system: columns "iterations, time, COMPONENT::VARIABLE[TYPE], ...",
    separated by ", "; reals are printed by std::to_string, i.e. C "%f" (6 decimals).
    """
    with open(path, newline="") as handle:
        rows = list(csv.reader(handle, skipinitialspace=True))
    header, body = rows[0], [row for row in rows[1:] if row]
    columns: dict[str, dict[str, list[str]]] = {}
    for index, title in enumerate(header[2:], start=2):
        component, _, rest = title.partition("::")
        variable = rest.rsplit("[", 1)[0]
        columns.setdefault(component, {})[variable] = [row[index] for row in body]
    return [int(row[0]) for row in body], columns


def relative_difference(a, b):
    """|a - b| / max(|a|, |b|), elementwise; 0 where both are 0."""
    import numpy as np

    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    scale = np.maximum(np.abs(a), np.abs(b))
    return np.divide(np.abs(a - b), scale, out=np.zeros_like(scale), where=scale > 0)


def compare(reference: dict, result: dict, steps: int, *, relative_to: str = "point") -> dict[str, float]:
    """Max relative difference per component over the common step indices of two drive.py reports.

    relative_to "point": |a - b| / max(|a|, |b|) at every time point and channel
    (the acceptance measure; ill-conditioned where a channel crosses zero);
    "channel": |a - b| / max over the flight of |a| of that channel.
    Raises HostFailed if the host did not reach every step 1..steps.
    """
    import numpy as np

    common = sorted(set(reference["steps"]) & set(result["steps"]))
    if not set(range(1, steps + 1)) <= set(common):
        raise HostFailed(f"host reached steps {result['steps'][:1]}..{result['steps'][-1:]}, "
                         f"expected 1..{steps}")
    worst = {}
    for component, rows in reference["outputs"].items():
        ref_at = dict(zip(reference["steps"], rows, strict=False))
        got_at = dict(zip(result["steps"], result["outputs"][component], strict=False))
        ref = np.array([ref_at[n] for n in common])
        got = np.array([got_at[n] for n in common])
        if relative_to == "point":
            worst[component] = float(relative_difference(ref, got).max())
        else:
            scale = np.abs(ref).max(axis=0)
            worst[component] = float((np.abs(ref - got).max(axis=0) / np.where(scale > 0, scale, 1.0)).max())
    return worst


def assert_flies_like(reference: dict, result: dict, steps: int, *, relative_to: str = "point") -> None:
    """Test helper: `result` matches `reference` within REL_TOL (see compare), ran the FMU's
    packed physics, and its candidate flew differently from its target (parameters arrived)."""
    import numpy as np

    worst = compare(reference, result, steps, relative_to=relative_to)
    assert max(worst.values()) < REL_TOL, f"max relative difference per component: {worst}"
    assert result["physics_files"] and all("/resources/rv6dof/" in f for f in result["physics_files"])
    target, candidate = (np.array(result["outputs"][c][-1]) for c in ("target", "candidate"))
    assert relative_difference(target, candidate).max() > 0.1, "candidate flew like the target"


def fmutool_executable() -> Path:
    """fmu-manipulation-toolbox's `fmutool`, next to this interpreter."""
    fmutool = Path(sys.executable).parent / "fmutool"
    if not fmutool.is_file():
        raise HostUnavailable(f"{fmutool} not found (pip install -e '.[hosts]')")
    return fmutool


def fmutool_command(fmu: Path) -> list[str]:
    """fmu-manipulation-toolbox's checker on the FMU (docs/interop.md shows this)."""
    return [str(Path(sys.executable).parent / "fmutool"), "-input", str(fmu), "-check"]
