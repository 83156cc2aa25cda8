"""`trajmatch surface` and `trajmatch robustness`: argparse, progress, printing.

Registered by orchestrator.cli.app's build_parser through `add_parsers(commands)`.
Each command's func(args) returns an exit code (0 complete, 1 points the
engine lost or a failed run, 130 interrupted: --resume continues) and raises
InputError for bad input (the main CLI prints it, exit 2). Computing lives in
orchestrator.studies.
"""

from typing import TYPE_CHECKING

from ..runtime.interrupt import stop_on_signals
from .common import (
    EXIT_FAILED,
    EXIT_INTERRUPTED,
    EXIT_OK,
    add_scenario_argument,
    add_verbosity_arguments,
    check_options,
    load_scenario_of,
    progress_tracker,
    say,
)


def _common(sub) -> None:
    add_scenario_argument(sub)
    sub.add_argument("-o", "--out", required=True, metavar="OUTDIR",
                     help="output folder, filled as points finish (see docs/scale.md)")
    again = sub.add_mutually_exclusive_group()
    again.add_argument("--resume", action="store_true",
                       help="continue the run in OUTDIR: compute only the missing points "
                            "(refused if the run's parameters differ)")
    again.add_argument("--force", action="store_true", help="replace an existing run folder")
    where = sub.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, default=None, metavar="N",
                       help="threads, or worker processes of a pool or a local Dask cluster "
                            "(default: one per core)")
    where.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                       help="run on an existing Dask cluster instead of a local one")
    where.add_argument("--serial", action="store_true", help="no Dask: every point in this process")
    sub.add_argument("--engine", choices=("auto", "threads", "pool", "dask"), default="auto",
                     help="where the points run: threads of this process, a process pool or a Dask "
                          "cluster; auto (default): threads, or Dask when an FMU runs Python")
    add_verbosity_arguments(sub)


def add_parsers(commands) -> None:
    """Register `surface` and `robustness` on the main CLI's subparsers."""
    surface = commands.add_parser(
        "surface", help="performance surface J over two design parameters, with cuts (Figs. 4-6)",
        description="J over a grid of two design parameters (default Ixx, I over their bounds) on "
                    "the slice through --result's optimum (its other parameters' values; without "
                    "--result: m at its upper bound, x_cm the reference's), the constraint boundary "
                    "and the optimum marked; cuts along constant Ixx/(I - m x_cm^2) and along I = I_max.")
    _common(surface)
    surface.add_argument("--x", default="Ixx", help="parameter along x (default Ixx)")
    surface.add_argument("--y", default="I", help="parameter along y (default I)")
    surface.add_argument("--grid", default="41x41", metavar="NXxNY", help="grid points (default 41x41)")
    surface.add_argument("--fix", action="append", metavar="NAME=VALUE[,NAME=VALUE]",
                         help="value of a non-axis parameter (default: --result's; without it m = upper "
                              "bound, x_cm = the reference's, others the candidate's); repeatable")
    surface.add_argument("--result", metavar="result.json", help="mark this optimum; its ratio "
                         "Ixx/(I - m x_cm^2) sets the ratio cut")
    surface.add_argument("--cut-points", type=int, default=None, metavar="N",
                         help="points along each cut (default: the larger grid count; 0: no cuts)")
    surface.set_defaults(func=cmd_surface)

    robustness = commands.add_parser(
        "robustness", help="Monte Carlo over the scenario's dispersions, and the second-design check",
        description="Fly N samples drawn from the scenario's robustness: dispersions around a "
                    "design (--result's optimum, or the candidate's values): distributions of J "
                    "and SMM epsilon, the probability that epsilon stays under "
                    "objective.epsilon_tolerance, and a perturbed second design.")
    _common(robustness)
    robustness.add_argument("--result", metavar="result.json", help="the nominal design (an optimum)")
    robustness.add_argument("--samples", type=int, default=None, metavar="N",
                            help="number of samples (default: robustness.samples)")
    robustness.add_argument("--seed", type=int, default=None, metavar="S",
                            help="seed of the samples (default: robustness.seed)")
    robustness.set_defaults(func=cmd_robustness)


if TYPE_CHECKING:
    from ..engines import EngineChoice


def engine_choice(args) -> "EngineChoice":
    from ..engines import EngineChoice

    if args.serial:
        return EngineChoice("serial")
    return EngineChoice("dask" if args.scheduler else args.engine, workers=args.workers,
                        scheduler=args.scheduler)


def start_local_workers(args) -> None:
    """With --engine dask and no --scheduler: start the local cluster's worker server now, so its
    imports overlap the scenario's loading (orchestrator.engines.worker_server)."""
    if args.engine == "dask" and not args.scheduler and not args.serial:
        from ..engines import worker_server

        worker_server.start()


class _Progress:
    """The jobs' on_start / on_point on standard error (a bar on a terminal, plain lines
    otherwise, nothing with -q: orchestrator.progress)."""

    def __init__(self, args, total: int, task: str, unit: str):
        from ..progress import PointProgress

        self.tracker = progress_tracker(args, task, total, "pt")
        points = PointProgress(self.tracker, unit)
        self.on_start, self.on_point = points.on_start, points.on_point

    def close(self) -> None:
        self.tracker.close()


def _grid(text: str) -> tuple[int, int]:
    """--grid NXxNY as (NX, NY); check_options checks the counts (the API's rule)."""
    from ..errors import InputError

    try:
        nx, ny = (int(p) for p in text.lower().split("x"))
    except ValueError:
        raise InputError("command line", [f"--grid {text}: must be NXxNY, e.g. 41x41"]) from None
    return nx, ny


def cmd_surface(args) -> int:
    from ..config.design import parse_design_assignments, read_result_design
    from ..report.drawing import Drawing, command_workers
    from ..studies.surface import plan_surface, surface_job

    grid = _grid(args.grid)
    check_options(workers=args.workers, grid=grid, cut_points=args.cut_points)
    start_local_workers(args)
    scenario = load_scenario_of(args)
    engine = engine_choice(args)
    optimum = read_result_design(args.result) if args.result else None
    plan = plan_surface(scenario, x=args.x, y=args.y, grid=grid,
                        fix=parse_design_assignments(args.fix, "--fix"), optimum=optimum, cut_points=args.cut_points)
    progress = _Progress(args, len(plan.points), f"surface {args.x} x {args.y}", "point")
    try:
        with Drawing(command_workers()) as drawing:    # it starts while the points fly
            summary = surface_job(scenario, plan, args.out, engine=engine, resume=args.resume, force=args.force,
                                  on_start=progress.on_start, on_point=progress.on_point, drawing=drawing)
    except KeyboardInterrupt:
        progress.close()
        say(f"interrupted: the points done are in {args.out}; add --resume to continue")
        return EXIT_INTERRUPTED
    with stop_on_signals():     # surface.json is written: the run is complete, whatever comes now
        return _surface_report(args, progress, summary)


def _surface_report(args, progress, summary: dict) -> int:
    progress.close()
    best = summary["best_feasible_grid_point"]
    lines = [f"{summary['points']} points: {summary['ok']} ok, {summary['failed']} failed, "
             f"{summary['errors']} lost by the engine ({summary['computed_now']} computed now, "
             f"{summary['wall_time_s']:.1f} s)",
             "slice: " + ", ".join(f"{k} = {v:.6g}" for k, v in summary["slice"].items())]
    if best:
        lines.append("best feasible grid point: J = {:.6g} at {}".format(
            best["J"], ", ".join(f"{k} = {best['design'][k]:.6g}" for k in (args.x, args.y))))
    lines += [f"note: {n}" for n in summary["notes"]]
    lines.append(f"wrote {summary['output']}")
    say(*lines)
    if summary["errors"]:
        say(f"{summary['errors']} points were lost by the engine; --resume computes them again")
        return EXIT_FAILED
    return EXIT_OK


def cmd_robustness(args) -> int:
    from ..config.design import read_result_design
    from ..report.drawing import Drawing, command_workers
    from ..studies.robustness import robustness_job

    check_options(workers=args.workers, samples=args.samples, seed=args.seed)   # before the progress bar
    start_local_workers(args)
    scenario = load_scenario_of(args)
    robustness = scenario.robustness_section()
    engine = engine_choice(args)
    design = read_result_design(args.result) if args.result else scenario.design(scenario.objective.candidate)
    samples = robustness.samples if args.samples is None else args.samples
    progress = _Progress(args, samples + 2, "robustness", "point")
    try:
        with Drawing(command_workers()) as drawing:      # it starts while the samples are flown
            summary = robustness_job(scenario, robustness, design, args.out, samples=args.samples,
                                     seed=args.seed, engine=engine, resume=args.resume, force=args.force,
                                     on_start=progress.on_start, on_point=progress.on_point, drawing=drawing)
    except KeyboardInterrupt:
        progress.close()
        say(f"interrupted: the samples done are in {args.out}; add --resume to continue")
        return EXIT_INTERRUPTED
    with stop_on_signals():     # robustness.json is written: the run is complete, whatever comes now
        progress.close()
        say(*robustness_report(summary))
        if summary["errors"]:
            say(f"{summary['errors']} samples were lost by the engine; --resume computes them again")
            return EXIT_FAILED
    return EXIT_OK


def robustness_report(summary: dict) -> list[str]:
    """The summary as text lines: nominal vs second design, then the sample statistics."""
    tolerance = summary["epsilon_tolerance"]
    lines = [f"{summary['samples']} samples (seed {summary['seed']}): {summary['ok']} ok, "
             f"{summary['failed']} failed, {summary['errors']} lost by the engine "
             f"({summary['computed_now']} points computed now, {summary['wall_time_s']:.1f} s)", ""]
    lines.append(f"{'design':<16}{'J':>14}{'epsilon':>12}")
    for label, entry in (("nominal", summary["nominal"]), ("second design", summary["second_design"])):
        if entry.get("status") == "ok":
            lines.append(f"{label:<16}{entry['J']:>14.6g}{entry['epsilon']:>12.4g}")
        else:
            lines.append(f"{label:<16}{entry.get('status', ''):>14}  {entry.get('message', '')}")
    ratio = summary["second_design"].get("J_ratio")
    if ratio is not None:
        lines.append(f"second design / nominal J = {ratio:.4g}")
    lines += ["", f"{'quantity':<12}{'mean':>12}{'p05':>12}{'p50':>12}{'p95':>12}"
              f"{'P(eps<=' + format(tolerance, 'g') + ')':>16}"]
    rows = [("J", summary["J"], None), ("epsilon", summary["epsilon"], summary["epsilon"])]
    rows += [(f"eps {n}", s, s) for n, s in summary["epsilon_channels"].items() if s["weighted"]]
    for name, stats, probability in rows:
        if not stats.get("n"):
            lines.append(f"{name:<12}{'no successful samples':>48}")
            continue
        text = "".join(f"{stats[k]:>12.4g}" for k in ("mean", "p05", "p50", "p95"))
        if probability:
            low, high = probability["interval_95"]
            text += f"{probability['probability']:>8.3f} [{low:.2f}, {high:.2f}]"
        lines.append(f"{name:<12}{text}")
    lines += [f"note: {n}" for n in summary["notes"]]
    lines.append(f"wrote {summary['output']}")
    return lines
