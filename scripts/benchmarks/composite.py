"""Issue 31's composite case (flight-test grade estimation): where a fit's trajectories go.

For each --seeds seed, scripts/make_synthetic_telemetry.py writes two flights of a known
truth at 20 Hz from the default start and from a steep one (-40 deg, a spin of 4 rad/s;
tests/matching/test_step_refinement.py's case), and --only picks which fits of them run,
one at a time, through the API (trajmatch.optimise, as the command):

  composite  the flights with a 5-sigma q gyro bias, time tags 20 ms late and 1 % of the
             cells wild at 10-30 sigma, fitted with a free q bias and time offset per flight
             and a soft_l1 loss at 3 sigma (models/scenarios/sensor_errors.yaml's recipe)
  clean      the same two flights without those errors, fitted by the same recipe minus
             the bias, the offset and the loss: the fit to compare the composite with
  single     the clean default flight alone (a clean single-flight fit)
  shipped    the shipped example (models/scenarios/example.yaml) and telemetry fit
             (models/scenarios/telemetry.yaml): their evaluations, J and status
  estimated  (not by default) the composite and clean fits with every sigma `estimate`:
             the noise relaxation's passes, each a whole fit with its own bounds

Each fit prints its trajectories (FMU runs, counted at FmuInstance.run: a design that
differs from one flown only in a bias or time offset is not flown again) per stage: the
sequential start's ranking and each flight alone, each pass of the noise relaxation (none
but with `estimated`: every other sigma is stated), the main solve split at each finite-difference step
refinement, the Cramer-Rao flights (central differences, 2 n + 1 designs x experiments), the
95 % intervals' (studies.intervals: two flights a parameter, and the profiles' refits) and
the optimum flown once more for the outputs; then its status, the worst |estimate - truth|
/ CRB, its wall time, and the composite's ratio to the clean fits.
"""

import contextlib
import io
import math
import sys
import tempfile
import time
from pathlib import Path

import yaml

from .harness import EXAMPLE, ROOT

REPEATS = 1
TRUTH = {"m": 12.5, "x_cm": -0.08, "Ixx": 0.66, "I": 5.9, "C_A_scale": 1.07}
BIAS_DPS, DELAY_S = 0.25, 0.020
STEEP = {"flight_path_angle_deg": -40.0, "p_bar_rad_s": 4.0}
FLIGHTS = ("flight", "steep")
TELEMETRY = ROOT / "models" / "scenarios" / "telemetry.yaml"
SENSOR_ERRORS = ROOT / "models" / "scenarios" / "sensor_errors.yaml"


def add_arguments(parser) -> None:
    parser.add_argument("--seeds", default="3,4", help="noise seeds of the default flight (the steep one's: +500)")
    parser.add_argument("--only", default="composite,clean,single,shipped",
                        help="composite,clean,single,shipped,estimated")


class Stages:
    """Counts FMU runs (FmuInstance.run) by the stage of the fit they belong to, by wrapping the
    functions that start each stage; a stage that no wrapper names is `other`."""

    def __init__(self):
        self.counts: dict[str, int] = {}
        self.labels: list[str] = ["other"]
        self.fits = 0
        self._undo: list = []

    def flown(self) -> None:
        self.counts[self.labels[-1]] = self.counts.get(self.labels[-1], 0) + 1

    def _wrap(self, owner, name: str, label) -> None:
        function = getattr(owner, name, None)
        if function is None:            # moved by a rewrite: its flights count as the caller's stage
            return
        stages = self

        def wrapper(*args, **kwargs):
            stages.labels.append(label(*args, **kwargs) if callable(label) else label)
            try:
                return function(*args, **kwargs)
            finally:
                stages.labels.pop()

        setattr(owner, name, wrapper)
        self._undo.append((owner, name, function))

    def __enter__(self):
        from orchestrator import jobs
        from orchestrator.fmi import master
        from orchestrator.matching import optimize
        from orchestrator.studies import fit, sequential

        run, refine, stages = master.FmuInstance.run, optimize._Objective.refine_step, self

        def counted(instance, *args, **kwargs):
            stages.flown()
            return run(instance, *args, **kwargs)

        def refined(objective):
            done = refine(objective)
            if done:
                stages.labels[-1] = f"{stages.labels[-1].split(': step')[0]}: step {objective.fd_step:g}"
            return done

        master.FmuInstance.run = counted
        optimize._Objective.refine_step = refined
        self._undo += [(master.FmuInstance, "run", run), (optimize._Objective, "refine_step", refine)]

        def solve(space, engine, starts, *args, **kwargs):
            self.fits += 1
            return f"fit pass {self.fits} ({starts[0][0]})"

        self._wrap(sequential, "ranking", "sequential: ranking")
        self._wrap(sequential, "optimise", lambda space, engine, starts, *a, **k: f"sequential: {starts[0][0]}")
        self._wrap(fit, "optimise", solve)
        self._wrap(fit, "information", lambda *a, **k: "Cramer-Rao" + (f" after pass {self.fits}" if self.fits > 1
                                                                        else ""))
        self._wrap(fit, "intervals", "95 % intervals (the linear checks and profiles)")
        for module in [m for name, m in list(sys.modules.items()) if name.startswith(jobs.__name__)]:
            if callable(getattr(module, "fit_flights", None)):     # where it is defined and where imported
                self._wrap(module, "fit_flights", lambda *a, **k: "outputs (the optimum once more)"
                           + (f" after pass {self.fits}" if self.fits > 1 else ""))
        return self

    def __exit__(self, *_exc):
        for owner, name, function in reversed(self._undo):
            setattr(owner, name, function)

    @property
    def total(self) -> int:
        return sum(self.counts.values())


def telemetry(folder: Path, seed: int, errors: bool) -> dict:
    """experiment name -> the CSV of that flight (seed; the steep one's seed + 500)."""
    sys.path.insert(0, str(ROOT / "scripts"))
    import make_synthetic_telemetry as generator

    options = {"bias": {"q_dps": BIAS_DPS}, "tag_delay_s": DELAY_S, "wild": (0.01, 10.0, 30.0)} if errors else {}
    paths = {}
    for k, name in enumerate(FLIGHTS):
        paths[name] = folder / f"{name}_{seed}{'_errors' if errors else ''}.csv"
        start = {"flight_path_angle": math.radians(STEEP["flight_path_angle_deg"]),
                 "p_bar": STEEP["p_bar_rad_s"]} if name == "steep" else None
        with contextlib.redirect_stdout(io.StringIO()):
            generator.main(seed + 500 * k, paths[name], truth=TRUTH, rate_hz=20.0, start=start, **options)
    return paths


def scenario_file(folder: Path, paths: dict, errors: bool, label: str, estimated: bool = False) -> Path:
    """sensor_errors.yaml's recipe over `paths`: with errors, its q bias and time offset free per
    flight and a soft_l1 loss at 3 sigma; without, neither the terms nor the loss; estimated:
    every channel's sigma `estimate`."""
    text = yaml.safe_load(SENSOR_ERRORS.read_text().replace("../vehicles/", f"{ROOT}/models/vehicles/"))
    template = text["experiments"][0]
    if not errors:
        template["reference"]["channels"]["q"].pop("bias")
        template["reference"].pop("time_offset_s")
    text["experiments"] = []
    for name, path in paths.items():
        experiment = yaml.safe_load(yaml.safe_dump(template))
        experiment.update(name=name, **({"initial_state": STEEP} if name == "steep" else {}))
        experiment["reference"]["file"] = str(path)
        if errors:
            experiment["reference"]["loss"] = {"kind": "soft_l1", "scale_sigma": 3.0}
        if estimated:
            for channel in experiment["reference"]["channels"].values():
                channel["sigma"] = "estimate"
        text["experiments"].append(experiment)
    scenario = folder / f"{label}.yaml"
    scenario.write_text(yaml.safe_dump(text, sort_keys=False))
    return scenario


def truth_of(parameters, errors: bool) -> dict:
    truth = dict(TRUTH)
    if errors:
        for name in FLIGHTS:
            truth[f"bias_q@{name}"] = math.radians(BIAS_DPS)
            truth[f"time_offset@{name}"] = DELAY_S
    return {k: v for k, v in truth.items() if k in parameters}


def one_fit(bench, label: str, scenario: Path, folder: Path, truth: dict | None) -> dict:
    """One fit through the API, its stages' trajectories and its figures as rows; returns them."""
    import trajmatch

    with Stages() as stages:
        began = time.perf_counter()
        fit = trajmatch.optimise(str(scenario), folder / f"run_{label}", force=True)
        wall = time.perf_counter() - began
    for stage, count in stages.counts.items():
        bench.value(f"{label}: {stage}", count, "traj")
    bench.value(f"{label}: trajectories", stages.total, "traj",
                f"{fit.status}; {fit.evaluations} evaluations, {fit.iterations} iterations")
    worst, where = float("nan"), ""
    if truth:
        errors = {k: abs(fit.parameters[k] - v) / fit.crlb[k] for k, v in truth.items() if k in fit.crlb}
        if errors:
            where = max(errors, key=errors.get)
            worst = errors[where]
    bench.value(f"{label}: worst |estimate - truth| / CRB", worst, "CRB", where)
    bench.value(f"{label}: wall", wall, "s", f"J {fit.J:.6g}; {fit.message[:160]}")
    return {"trajectories": stages.total, "status": str(fit.status), "worst": worst, "wall": wall,
            "evaluations": fit.evaluations, "J": fit.J}


def run(bench, args) -> None:
    import orchestrator  # noqa: F401  (first: one BLAS thread, as in the command)

    parts = [p.strip() for p in args.only.split(",")]
    with tempfile.TemporaryDirectory(prefix="composite-") as name:
        folder = Path(name)
        if "shipped" in parts:
            shipped(bench, folder)
        for seed in (int(s) for s in args.seeds.split(",")):
            found = {}
            if "composite" in parts:
                paths = telemetry(folder, seed, errors=True)
                found["composite"] = one_fit(bench, f"seed {seed} composite",
                                             scenario_file(folder, paths, True, f"composite_{seed}"), folder,
                                             truth_of(set(TRUTH) | {f"{t}@{n}" for t in ("bias_q", "time_offset")
                                                                    for n in FLIGHTS}, True))
            clean = telemetry(folder, seed, errors=False) if {"clean", "single"} & set(parts) else {}
            if "clean" in parts:
                found["clean"] = one_fit(bench, f"seed {seed} clean two flights",
                                         scenario_file(folder, clean, False, f"clean_{seed}"), folder, dict(TRUTH))
            if "single" in parts:
                found["single"] = one_fit(bench, f"seed {seed} clean single flight",
                                          scenario_file(folder, {"flight": clean["flight"]}, False, f"single_{seed}"),
                                          folder, dict(TRUTH))
            if "estimated" in parts:
                for errors, name in ((True, "composite"), (False, "clean two flights")):
                    paths = telemetry(folder, seed, errors=errors)
                    one_fit(bench, f"seed {seed} {name}, sigma estimated",
                            scenario_file(folder, paths, errors, f"estimated_{name[:5]}_{seed}", estimated=True),
                            folder, truth_of(set(TRUTH) | {f"{t}@{n}" for t in ("bias_q", "time_offset")
                                                           for n in FLIGHTS}, errors))
            if "composite" in found:
                for other in ("clean", "single"):
                    if other in found:
                        bench.ratio(f"seed {seed}: composite / {other} trajectories",
                                    found["composite"]["trajectories"], found[other]["trajectories"])
                bench.check(f"seed {seed}: composite converged, the truth within 3 CRB",
                            found["composite"]["status"] == "converged" and found["composite"]["worst"] < 3.0,
                            f"{found['composite']['status']}, {found['composite']['worst']:.2f} CRB")


def shipped(bench, folder: Path) -> None:
    """The shipped example and telemetry fit: trajectories, evaluations (result.json), J, status."""
    import trajmatch

    for label, scenario in (("example", EXAMPLE), ("telemetry", TELEMETRY)):
        with Stages() as stages:
            began = time.perf_counter()
            fit = trajmatch.optimise(str(scenario), folder / f"run_{label}", force=True)
            wall = time.perf_counter() - began
        bench.value(f"{label}: evaluations", fit.evaluations, "", f"{fit.status}; J {fit.J:.5g}; "
                    f"{stages.total} FMU runs in all; {', '.join(f'{k} {v}' for k, v in stages.counts.items())}")
        bench.value(f"{label}: wall", wall, "s",
                    ", ".join(f"{k}={v:.6g}" for k, v in fit.parameters.items()))
