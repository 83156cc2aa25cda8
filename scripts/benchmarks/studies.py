"""The example optimisation, the robust design, the status on telemetry, the thrust goals.

--only picks some of (default: optimize,robust,thrust; status takes minutes):
  optimize  the example optimisation from the similarity guess and from the box centre,
            serially (the baseline) and on --workers threads, in turns: wall time, and
            the wall time during which at least one trajectory was being flown (on
            threads several overlap, so it is less than their sum); evaluations, SLSQP
            iterations, the final J and where it ends. Checks that the threads' optimum
            equals the serial one to the last bit.
  robust    `optimize --robust --samples` on --workers processes: the robust stage's wall
            time and trajectories, the whole command's; the identifiability report's
            extra trajectories (goal <= 2n + 1); the nominal and robust optima compared.
  status    for --seeds noise seeds of scripts/make_synthetic_telemetry.py, the shipped
            recipe's fit (models/scenarios/telemetry.yaml): how many end `converged` (and
            how many omega <= 1e-6 alone would call so), the largest |estimate - truth|
            in Cramer-Rao bounds of x_cm, Ixx, I, chi-square per degree of freedom; then
            the sigmas stated 10 times too small: every fit must warn.
  thrust    a design of thrust_augmented.yaml (--thrust-result: an optimize run's
            result.json; default the scenario's start): the speed channel's SMM epsilon
            over the old window (goal <= 1e-4) and the whole one (<= 1e-3), with thrust
            and with the motor off; the lowest altitude with the speed matched; with a
            result, its evaluations (goal <= 300) and wall time (<= 60 s).
"""

import contextlib
import io
import json
import re
import tempfile
import threading
import time
from pathlib import Path

from .harness import EXAMPLE, ROOT

REPEATS = 3
TELEMETRY = ROOT / "models" / "scenarios" / "telemetry.yaml"
THRUST = ROOT / "models" / "scenarios" / "thrust_augmented.yaml"
DETERMINED = ("x_cm", "Ixx", "I")
THRUST_GOALS = {"old": 1e-4, "whole": 1e-3}


def add_arguments(parser) -> None:
    parser.add_argument("--only", default="optimize,robust,thrust", help="optimize,robust,status,thrust")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--samples", type=int, default=32, help="robust: N dispersed cases per design")
    parser.add_argument("--check", type=int, default=None, help="robust: fresh cases of the comparison")
    parser.add_argument("--k", type=float, default=0.0, help="robust: J = mean + k std")
    parser.add_argument("--fmu", default=None, help="robust: another FMU (e.g. build/RV6DOF_native.fmu)")
    parser.add_argument("--seeds", type=int, default=60, help="status: noise seeds")
    parser.add_argument("--thrust-result", type=Path, default=None, help="thrust: an optimize run's result.json")


def run(bench, args) -> None:
    for part in args.only.split(","):
        {"optimize": optimize, "robust": robust, "status": status, "thrust": thrust}[part.strip()](bench, args)


class FlightClock:
    """Wraps FmuInstance.run to record each trajectory's (start, end) wall times."""

    def __init__(self):
        from orchestrator.fmi import master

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


def optimize(bench, args) -> None:
    import numpy as np

    import orchestrator  # noqa: F401  (first: one BLAS thread, as in the command)
    from orchestrator.config.scenario import load_scenario
    from orchestrator.engines import make_engine
    from orchestrator.jobs import scenario_fmu
    from orchestrator.matching.cases import CaseEvaluator
    from orchestrator.matching.design_space import DesignSpace
    from orchestrator.matching.optimize import Settings, optimise
    from orchestrator.matching.similarity import guess_for

    scenario = load_scenario(EXAMPLE)
    fmu = scenario_fmu(scenario)
    space = DesignSpace.for_scenario(scenario)
    clock = FlightClock()
    with CaseEvaluator(scenario, fmu) as evaluator:
        guess = guess_for(scenario, evaluator, space)
        starts = {"similarity guess": guess.design, "box centre": space.to_design(np.full(len(space.free), 0.5))}
        for label, design in starts.items():
            engines = {kind: make_engine(kind, scenario, fmu, workers=workers, evaluator=evaluator)
                       for kind, workers in (("serial", 1), ("threads", args.workers))}
            results, busy = {}, {}
            try:
                for kind, engine in engines.items():
                    engine.map([guess.design] * (1 if kind == "serial" else args.workers))  # instances made

                def solve(kind, engine, label=label, design=design, results=results, busy=busy):
                    clock.spans.clear()
                    results[kind] = optimise(space, engine, [(label, design)], Settings.of(scenario.optimization))
                    busy.setdefault(kind, []).append((clock.busy(), sum(b - a for a, b in clock.spans)))

                bench.compare({f"{label}: {kind} x{1 if kind == 'serial' else args.workers}":
                               (lambda k=kind, e=engine: solve(k, e)) for kind, engine in engines.items()})
            finally:
                for engine in engines.values():
                    engine.close()
            for kind, result in results.items():
                best = result.best
                flying, total = min(busy[kind])
                where = ", ".join(f"{k}={best.design[k]:.4f}" for k in ("m", "x_cm", "Ixx", "I"))
                bench.value(f"{label}: {kind}: flying", flying, "s", f"sum over trajectories {total:.3f} s")
                bench.value(f"{label}: {kind}: final J", best.J, "",
                            f"{result.evaluations} evaluations, {best.iterations} iterations; {where} / "
                            f"{', '.join(best.active) or '-'}")
            serial, threads = results["serial"].best, results["threads"].best
            bench.check(f"{label}: the threads' optimum equals the serial one bit for bit",
                        (serial.J, serial.design) == (threads.J, threads.design))


def robust(bench, args) -> None:
    import dataclasses

    from orchestrator.config.scenario import load_scenario
    from orchestrator.io.output_folder import OutputFolder
    from orchestrator.jobs import RunRequest, optimize_job
    from orchestrator.report.identifiability import robust_report

    scenario = load_scenario(EXAMPLE)
    if args.fmu:
        scenario = dataclasses.replace(scenario, fmu=Path(args.fmu).resolve())
    summaries = []

    def whole():
        with tempfile.TemporaryDirectory() as tmp, OutputFolder(Path(tmp) / "robust") as out:
            summaries.append(optimize_job(scenario, out, RunRequest(workers=args.workers, robust=args.samples,
                                                                    robust_k=args.k, robust_check=args.check)))

    bench.time(f"optimize --robust {args.samples} on {args.workers} processes (nominal, report, fallback, robust, "
               "comparison)", whole, repeats=1)
    summary = summaries[-1]
    stage, report = summary["robust"], summary["identifiability"]
    n = len(report["free"])
    bench.value("robust stage", stage["wall_time_s"], "s",
                f"{stage['iterations']} iterations, {stage['trajectories']} trajectories "
                f"({stage['trajectories'] / stage['wall_time_s']:.1f} per s); FMU {scenario.fmu.name}")
    bench.check(f"identifiability report: at most 2n + 1 = {2 * n + 1} extra trajectories",
                report["trajectories_flown"] <= 2 * n + 1, f"{report['trajectories_flown']}")
    for line in robust_report(stage).splitlines():
        bench.note(f"  {line}")


def scenario_for(folder: Path, csv: Path, sigma_factor: float = 1.0) -> Path:
    """The shipped telemetry recipe on `csv`, every sigma times `sigma_factor`, written to `folder`."""
    text = TELEMETRY.read_text().replace("../vehicles/", f"{ROOT / 'models' / 'vehicles'}/")
    text = text.replace("../telemetry/synthetic_flight.csv", str(csv))
    if sigma_factor != 1.0:
        text = re.sub(r"sigma: ([0-9.e-]+)", lambda m: f"sigma: {float(m.group(1)) * sigma_factor:g}", text)
    path = folder / f"scenario_{sigma_factor:g}.yaml"
    path.write_text(text)
    return path


def _fit(scenario: Path, out: Path) -> dict:
    from orchestrator.cli import main as trajmatch

    with contextlib.redirect_stdout(io.StringIO()):
        code = trajmatch(["optimize", str(scenario), "-o", str(out), "--force", "--quiet"])
    if code != 0:
        raise SystemExit(f"{scenario}: exit {code}")
    return json.loads((out / "result.json").read_text())


def status(bench, args) -> None:
    from scripts import make_synthetic_telemetry as synthetic

    rows, warned, good_warned = [], 0, 0
    began = time.perf_counter()
    with tempfile.TemporaryDirectory() as temporary:
        folder = Path(temporary)
        for seed in range(1, args.seeds + 1):
            csv = folder / f"flight_{seed}.csv"
            with contextlib.redirect_stdout(io.StringIO()):
                synthetic.main(seed, csv)
            result = _fit(scenario_for(folder, csv), folder / f"fit_{seed}")
            bounds = result["cramer_rao"]["bounds"]["all"]
            error = max(abs(result["parameters"][p] - synthetic.TRUTH[p]) / bounds[p] for p in DETERMINED)
            rows.append((result["status"], result["optimality"]["measure"], error,
                         result["fit_quality"]["per_degree_of_freedom"]))
            good_warned += result["fit_quality"]["warning"] is not None
            wrong = _fit(scenario_for(folder, csv, 0.1), folder / f"wrong_{seed}")
            warned += wrong["fit_quality"]["warning"] is not None
    n = len(rows)
    errors = sorted(error for *_x, error, _q in rows)
    ratios = sorted(q for *_x, q in rows)
    bench.value(f"status: {2 * n} fits", time.perf_counter() - began, "s")
    bench.value("status: converged", 100 * sum(s == "converged" for s, *_ in rows) / n, "%",
                f"of {n}; by omega <= 1e-6 alone {sum(omega <= 1e-6 for _s, omega, *_ in rows)}")
    bench.value(f"status: largest |estimate - truth| / CRB over {', '.join(DETERMINED)}, median", errors[n // 2], "",
                f"max {errors[-1]:.2f}")
    bench.value("status: chi-square per degree of freedom, median", ratios[n // 2], "",
                f"{ratios[0]:.3f} to {ratios[-1]:.3f}; {good_warned} warned")
    bench.check("status: sigmas stated 10 x too small: every fit warned", warned == n, f"{warned} of {n}")


def thrust(bench, args) -> None:
    from orchestrator.config.scenario import load_scenario
    from orchestrator.matching.evaluation import Evaluator
    from orchestrator.studies.thrust import thrust_study

    scenario = load_scenario(THRUST)
    result = json.loads(args.thrust_result.read_text()) if args.thrust_result else None
    design = result["parameters"] if result else scenario.design(scenario.objective.candidate)
    bench.note("thrust: design " + ", ".join(f"{k} = {v:.6g}" for k, v in design.items()))
    studies = []

    def study():
        with Evaluator(scenario) as evaluator:
            studies.append((thrust_study(evaluator, design), evaluator.target.names[:11]))

    bench.time("thrust: the study (flights with and without the motor)", study, repeats=1)
    made, names = studies[-1]
    weights, comparison = scenario.objective.weights, made.comparison
    for flight, entry in comparison["flights"].items():
        bench.check(f"thrust: {flight} flown", entry["ok"], entry["message"])
        if not entry["ok"]:
            continue
        for window, goal in THRUST_GOALS.items():
            scores = entry[window]
            label = comparison["windows"][window]["label"]
            bench.value(f"thrust: {flight}, {label}: speed epsilon", scores["speed_epsilon"], "",
                        f"({'meets' if scores['speed_epsilon'] <= goal else 'misses'} {goal:g}); J {scores['J']:.5g}; "
                        f"epsilon {scores['epsilon']:.4g}")
            for key in ("J_channels", "epsilon_channels"):
                bench.note(f"    {key:16s} " + " ".join(f"{n}={v:.3g}" for n, v, w in
                                                        zip(names, scores[key].values(), weights, strict=True) if w))
        matched = entry["speed_matched_to"]
        bench.value(f"thrust: {flight}: speed matched down to", matched["altitude_ft"], "ft",
                    f"|dV|/V <= {comparison['speed_matched_tolerance']:g}, t = {matched['time_s']:.2f} s"
                    f"{', the whole window' if matched['whole_window'] else ''}; max |dV|/V "
                    f"{matched['max_relative_error']:.3g}")
    motor = made.summary
    bench.note(f"thrust: motor m_p {motor['propellant_mass_kg']:.4f} kg at {motor['propellant_station_m']:+.4f} m; "
               f"total impulse {motor['total_impulse_N_s']:.1f} N s, peak thrust {motor['peak_thrust_N']:.1f} N, "
               f"burn time {motor['burn_time_s']:.2f} s, propellant left {motor['propellant_left_kg']:.4f} kg")
    if result:
        evaluations = result.get("evaluations_total", result["evaluations"])
        bench.value(f"thrust: optimisation ({result['fmu_kind']} FMU) evaluations in all", evaluations, "",
                    f"{result['evaluations']} SLSQP; {'meets' if evaluations <= 300 else 'misses'} 300")
        bench.value("thrust: optimisation wall time", result["wall_time_s"], "s",
                    f"{'meets' if result['wall_time_s'] <= 60 else 'misses'} 60 s")
