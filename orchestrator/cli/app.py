"""`trajmatch`: the command-line front end (argparse, printing, exit codes).

Exit codes: 0 ok, 1 the run failed, 2 bad input (a message naming the file,
key and value; no traceback). Computing lives in orchestrator.jobs and orchestrator.studies.
"""

import argparse
import logging
import sys
from pathlib import Path

from ..config.parameters import FREE_PARAMETERS
from ..errors import InputError, RunError, os_error_text
from ..paths import PYTHON_FMU as DEFAULT_FMU
from ..runtime.interrupt import ignore_stop_signals, stop_on_signals
from .common import (
    EXIT_BAD_INPUT,
    EXIT_FAILED,
    EXIT_INTERRUPTED,
    EXIT_OK,
    add_scenario_argument,
    add_verbosity_options,
    check_options,
    command_logging,
    design_from,
    input_files,
    load_scenario_of,
    progress_tracker,
    say,
)
from .identify import add_parser as add_identify
from .identify import add_robust_arguments, optimize_reports

log = logging.getLogger("trajmatch.cli.app")

def cmd_build(args) -> int:
    from ..builds.products import NATIVE_VEHICLE, PRODUCTS, THRUST_LAW, VEHICLE, ensure

    destinations = {VEHICLE: Path(args.output), NATIVE_VEHICLE: Path(args.native_output),
                    THRUST_LAW: Path(args.thrust_law_output)}
    progress = progress_tracker(args, "build", len(PRODUCTS), "file")
    try:
        for done, product in enumerate(PRODUCTS, 1):      # in turn: each is printed when done
            result = ensure(product, destinations.get(product), force=args.force)
            say(f"{'built' if result.rebuilt else 'up to date'}: {result.path}")
            if result.platforms:   # a native FMU: which platforms it holds, which are missing
                say(f"  {result.summary()}")
            progress.update(done, detail=f"{done}/{len(PRODUCTS)} files, {result.path.name} "
                                         f"{'built' if result.rebuilt else 'up to date'}")
    finally:
        progress.close()
    return EXIT_OK


def cmd_similarity(args) -> int:
    from ..config.scenario import SIMILARITY_FROM_FILE
    from ..jobs import similarity_job
    from ..report.text import design_table, similarity_report

    scenario = load_scenario_of(args)
    if scenario.experiments:     # each experiment with a reference component: its own guess
        named = [(e.name, scenario.for_experiment(e.name)) for e in scenario.experiments if not e.from_file]
        if not named:
            raise InputError(scenario.source.name, [f"experiments: every reference is a file: {SIMILARITY_FROM_FILE}"])
        skipped = [e.name for e in scenario.experiments if e.from_file]
    else:
        named, skipped = [("", scenario)], []
    records = {}
    for name, single in named:
        summary = similarity_job(single)
        guess, evaluation = summary["guess"], summary["evaluation"]
        say(*([f"experiment {name} (reference {single.objective.reference}):"] if name else []),
            similarity_report(guess), "",
            design_table({"full weight": summary["reference"], "similarity guess": guess.design},
                         {"full weight": (0.0, 0.0), "similarity guess": (evaluation.J, evaluation.epsilon)}),
            *([""] if name else []))
        records[name] = {"initial_guess": guess.design, "rules": [vars(r) for r in guess.rules],
                         "ratios": [{**vars(r), "matched": r.matched} for r in guess.ratios],
                         "J": evaluation.J, "epsilon": evaluation.epsilon}
    for name in skipped:
        say(f"experiment {name}: no similarity guess: {SIMILARITY_FROM_FILE}")
    if args.out:
        from ..io.output_folder import OutputFolder

        with OutputFolder(args.out, args.force, input_files(args, scenario)) as out:
            out.write_json("similarity.json", records[""] if "" in records else
                           {"experiments": records, "file_references": skipped})
        say(f"wrote {out.path}")
    return EXIT_OK


def cmd_simulate(args) -> int:
    from ..report.drawing import Drawing, command_workers

    with Drawing(command_workers()) as drawing:      # it starts before the imports, the input and the job
        from ..io.output_folder import OutputFolder
        from ..report.text import channel_table, design_table

        scenario = load_scenario_of(args)
        design = design_from(args, scenario)
        out = OutputFolder(args.out, args.force, input_files(args, scenario))
        with out:
            from ..jobs import simulate_job

            summary = simulate_job(scenario, design, out, drawing)
        if scenario.experiments:
            return _said_experiments(summary, out)
    path = out.path
    say(design_table({"full weight": summary["reference"], "candidate": design},
                      {"full weight": (0.0, 0.0), "candidate": (summary["J"], summary["epsilon"])},
                      {"candidate": summary["motor"]} if "motor" in summary else None))
    if not summary["ok"]:
        say(f"candidate failed: {summary['message']}", f"wrote {path}")
        return EXIT_FAILED
    say("", channel_table(summary["J_channels"], summary["epsilon_channels"],
                           scenario.objective.weights), *thrust_report(summary, scenario.objective.weights),
        f"wrote {path}")
    return EXIT_OK


def _said_experiments(summary: dict, out) -> int:
    """simulate's report for a scenario with experiments: the design, each experiment's scores,
    fit quality; its exit code."""
    from ..matching.fit_quality import quality_line
    from ..report.text import experiment_lines

    quality = summary.get("fit_quality")
    say("design: " + ", ".join(f"{k}={v:.6g}" for k, v in summary["parameters"].items()), "",
        *experiment_lines(summary),
        *([quality_line(quality)] + ([f"warning: {quality['warning']}"] if quality["warning"] else [])
          if quality else []),
        *([] if summary["ok"] else [f"candidate failed: {summary['message']}"]), f"wrote {out.path}")
    return EXIT_OK if summary["ok"] else EXIT_FAILED


def thrust_report(summary: dict, weights) -> list[str]:
    """With a motor: the no-thrust vs thrust comparison (else nothing)."""
    from ..report.text import thrust_comparison_table

    if "thrust_comparison" not in summary:
        return []
    return ["", "No thrust (the motor's mode off) vs thrust, the same design:",
            thrust_comparison_table(summary["thrust_comparison"], weights)]


def optimize_report(summary: dict, weights) -> list[str]:
    """The optimisation's numbers as text: the design table, local optima, status."""
    from types import SimpleNamespace

    from ..report.text import design_table, local_optima_table

    lines = ["", design_table(
        {"full weight": summary["reference"], "similarity guess": summary["initial_guess"],
         "optimum": summary["parameters"]},
        {"full weight": (0.0, 0.0), "similarity guess": (summary["J_initial"], summary["epsilon_initial"]),
         "optimum": (summary["J"], summary["epsilon"])},
        {"optimum": summary["motor"]} if "motor" in summary else None)]
    optima = summary["local_optima"]
    if len(optima) > 1:
        lines += ["", "Local optima:", local_optima_table([SimpleNamespace(**o) for o in optima])]
    lines += thrust_report(summary, weights)
    lines += ["", *optimize_reports(summary)]
    lines += ["", f"status: {summary['status']} ({summary['message']})",
              f"optimality: {summary['optimality']['measure']:.3g} (tolerance "
              f"{summary['optimality']['tolerance']:g}; {summary['optimality']['method']}, "
              f"{summary['optimality']['jacobian']} differences)",
              f"active: {', '.join(summary['active_bounds']) or 'none'}", _effort(summary)]
    return lines


def _effort(summary: dict) -> str:
    """Iterations, evaluations and every trajectory flown (with --robust, one robust evaluation
    flies its N dispersed cases)."""
    flown = summary.get("evaluations_total", summary["evaluations"])
    if "robust" in summary:
        done = (f"{summary['evaluations']} robust objective evaluations of "
                f"{summary['robust']['samples']} dispersed cases each")
    else:
        done = f"{summary['evaluations']} trajectory evaluations"
    return (f"{summary['iterations']} iterations, {done}; {flown} trajectories flown in all "
            f"(with the identifiability report{', the robust design and its check' if 'robust' in summary else ''}), "
            f"{summary['wall_time_s']:.1f} s")


class _OptimizeProgress:
    """optimize's callbacks: the similarity report on standard output once the guess is made,
    then the solver's iterations and the steps after it on standard error (a bar on a
    terminal, plain lines otherwise, nothing with -q: orchestrator.progress)."""

    def __init__(self, args, scenario):
        from ..progress import IterationProgress

        config = scenario.optimization
        runs = 1 + args.multistart + (1 if args.robust else 0)
        self.tracker = progress_tracker(args, "optimize", config.max_iterations * runs, "it")
        iterations = IterationProgress(self.tracker, config.method, config.max_iterations)
        self.on_iteration, self.on_step = iterations.on_iteration, iterations.on_step

    def on_guess(self, guess) -> None:
        from ..report.text import similarity_report

        say(similarity_report(guess), "")

    def close(self) -> None:
        self.tracker.close()


def cmd_optimize(args) -> int:
    """Optimise; SIGINT/SIGTERM stop it between evaluations, the best point is written (exit 130/143)."""
    from ..report.drawing import Drawing, command_workers

    check_options(workers=args.workers, multistart=args.multistart, seed=args.seed, robust=args.robust,
                  robust_k=args.robust_k, robust_check=args.robust_check)
    with stop_on_signals() as stop, Drawing(command_workers()) as drawing:    # it starts before the imports
        from ..config.scenario import check_robust
        from ..io.output_folder import OutputFolder

        scenario = load_scenario_of(args)
        if args.workers is None:
            check_options(scenario.source.name, "optimization.{}".format, workers=scenario.optimization.workers)
        check_robust(scenario, args.robust, args.robust_k, args.robust_check)
        if scenario.experiments and args.start:
            _check_fit_start(args.start, scenario)
        if args.profile is not None and (not scenario.experiments or args.profile not in scenario.optimization.free):
            raise InputError("command line", [f"--profile {args.profile}: must be a free parameter of a scenario "
                                              f"with experiments ({', '.join(scenario.optimization.free)})"])
        out = OutputFolder(args.out, args.force, input_files(args, scenario))
        progress = _OptimizeProgress(args, scenario)

        def on_result(summary):
            progress.close()
            say(*optimize_report(summary, scenario.objective.weights))

        if scenario.experiments:
            on_result = _fit_report(progress)
        try:
            with out:
                from ..jobs import Listeners, optimize_job

                summary = optimize_job(scenario, out, run_request(args),
                                       Listeners(on_iteration=progress.on_iteration, on_guess=progress.on_guess,
                                                 on_step=progress.on_step, on_result=on_result, should_stop=stop),
                                       drawing=drawing)
        finally:
            progress.close()
        _say_written(summary, out)
    return outcome_code(summary["status"], stop)


def _say_written(summary: dict, out) -> None:
    """The end of a run on standard output: where a stop signal interrupted it, and its folder."""
    if "stopped_during" in summary:
        say(f"interrupted during {summary['stopped_during']}: result.json records it")
    say(f"wrote {out.path}")




def run_request(args):
    """optimize's options as the jobs take them (orchestrator.jobs.RunRequest)."""
    from ..jobs import RunRequest

    return RunRequest(multistart=args.multistart, seed=args.seed, workers=args.workers, start=args.start,
                      engine=args.engine, scheduler=args.scheduler, robust=args.robust or 0,
                      robust_k=args.robust_k, robust_check=args.robust_check, profile=args.profile)


def outcome_code(status: str, stop) -> int:
    """The exit code of what result.json records: 128 + the signal (130 without one) when it
    says interrupted, else 0 or 1. A signal arriving after it was written changes nothing:
    the run it records is complete."""
    from ..matching.status import RunStatus

    if status == RunStatus.INTERRUPTED:
        return stop.exit_code if stop.requested else EXIT_INTERRUPTED
    return EXIT_OK if status in set(RunStatus) and RunStatus(status).finished else EXIT_FAILED


def _check_fit_start(start: str, scenario) -> None:
    """--start for a scenario with experiments, by the rule of its optimization.start
    (orchestrator.config.scenario.start_problem); before the output folder is made."""
    from ..config.scenario import start_problem

    problem = start_problem(start, scenario.experiments)
    if problem:
        raise InputError("command line", [f"--start: {problem}"])


def _fit_report(progress):
    """optimize's report of a scenario with experiments, printed once its result is known: the
    fitted parameters and their bounds, fit quality, status, noise estimate, outliers, profile."""
    from ..matching.fit_quality import quality_line
    from ..report.identifiability import robust_report
    from ..report.text import fit_table, profile_line

    def on_result(summary):
        progress.close()
        o = summary["optimality"]
        quality = summary.get("fit_quality")
        say(fit_table(summary), "",
            *([quality_line(quality)] + ([f"warning: {quality['warning']}"] if quality["warning"] else [])
              if quality else []),
            f"status: {summary['status']} ({summary['message']})",
            f"optimality: {o['measure']:.3g} (tolerance {o['tolerance']:g}; {o['method']}, "
            f"{o['jacobian']} differences)",
            f"{summary['iterations']} iterations, {summary['evaluations']} designs flown in every experiment, "
            f"{summary['wall_time_s']:.1f} s")
        record = summary.get("noise_estimate")
        if record:
            sigmas = "; ".join(f"{name}: " + ", ".join(f"{c} {v['sigma']:.4g} {v['unit']}" for c, v in channels.items())
                               for name, channels in record["sigmas"].items())
            say(f"noise estimated in {len(record['passes'])} passes"
                f"{'' if record['converged'] else ' (not settled: the pass limit)'}: {sigmas} (no fit quality: "
                "the noise comes from these residuals)")
        for name, found in summary.get("outliers", {}).items():
            if found["count"]:
                advice = ("; a robust loss (the reference's loss: soft_l1) down-weights them"
                          if found["loss"] == "linear" else "")
                say(f"experiment {name}: {found['count']} samples beyond {found['limit_sigma']:g} sigma "
                    f"(result.json's outliers lists them; loss {found['loss']}{advice})")
        if summary.get("profile"):
            say(profile_line(summary["profile"]))
        if "robust" in summary:
            say("", robust_report(summary["robust"]))

    return on_result


def cmd_export_ssp(args) -> int:
    from ..fmi.ssp import SSPError, output_problem
    from ..jobs import export_ssp_job

    where = output_problem(Path(args.out))       # before the target is flown
    if where:
        raise InputError("command line", [f"-o {args.out}: {where}"])
    scenario = load_scenario_of(args)
    design = design_from(args, scenario)
    exports = _ssp_exports(args, scenario, design)
    for scenario_of, design_of, path in exports:
        try:
            summary = export_ssp_job(scenario_of, design_of, path)
        except SSPError as error:
            raise InputError(str(path), [str(error)]) from None
        say(f"wrote {summary['path']} (components {', '.join(summary['components'])}; "
            f"stop {summary['stop_time']:g} s, step {summary['step_size']:g} s)",
            f"run it: ecos simulate --path {summary['path']} --parameterSet {summary['parameter_set']} "
            f"--stopTime {summary['stop_time']!r} --stepSize {summary['step_size']!r}")
    return EXIT_OK


def _ssp_exports(args, scenario, design: dict) -> list[tuple]:
    """(scenario, design, archive) of each export: the scenario itself, or for a scenario with
    experiments the one --experiment names, or each as OUT_<experiment>.ssp when there are several
    (one: OUT itself). An experiment's scenario is its own start, environment and reference."""
    from ..jobs import experiment_scenario

    out = Path(args.out)
    if args.experiment is not None and not scenario.experiments:
        raise InputError("command line", [f"--experiment {args.experiment}: the scenario has no experiments:"])
    if not scenario.experiments:
        return [(scenario, design, out)]
    names = [e.name for e in scenario.experiments]
    if args.experiment is not None and args.experiment not in names:
        raise InputError("command line", [f"--experiment {args.experiment}: not an experiment of "
                                          f"{scenario.source.name} ({', '.join(names)})"])
    chosen = [args.experiment] if args.experiment is not None else names
    several = len(chosen) > 1
    return [(experiment_scenario(scenario, name), scenario.fmu_design(design, name),
             out.with_name(f"{out.stem}_{name}{out.suffix}") if several else out) for name in chosen]


def build_parser() -> argparse.ArgumentParser:
    from .. import __version__

    parser = argparse.ArgumentParser(
        prog="trajmatch",
        description="Trajectory-matching flight-path optimisation: design a vehicle's mass "
                    "properties so its six-DOF motion matches a target vehicle's.")
    parser.add_argument("--version", action="version", version=f"trajmatch {__version__}")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    build_help = ("build the RV6DOF FMUs (Python; native FMI 2 and FMI 3, for every platform with an "
                  "installed compiler), the ThrustLaw FMUs (Python, native) and the master's compiled "
                  "stepping loop, only when their sources changed")
    build = commands.add_parser("build", help=build_help, description=build_help[0].upper() + build_help[1:]
                                + ": build/RV6DOF.fmu (pythonfmu, from fmu_src/RV6DOF.py and the rv6dof "
                                "package), build/RV6DOF_native.fmu (compiled from fmu_src/native/, FMI 2.0) "
                                "and build/RV6DOF_native3.fmu (FMI 3.0), build/ThrustLaw.fmu, "
                                "build/ThrustLaw_native.fmu and "
                                "build/trajmatch_stepper.so. Each FMU is validated before it replaces the old one.")
    build.add_argument("-o", "--output", default=str(DEFAULT_FMU), help="FMU path (default build/RV6DOF.fmu)")
    build.add_argument("--native-output", default=str(DEFAULT_FMU.with_name("RV6DOF_native.fmu")),
                       help="native FMU path (default build/RV6DOF_native.fmu)")
    build.add_argument("--thrust-law-output", default=str(DEFAULT_FMU.with_name("ThrustLaw.fmu")),
                       help="thrust-law FMU path (default build/ThrustLaw.fmu)")
    build.add_argument("--force", action="store_true", help="rebuild even if up to date")
    build.set_defaults(func=cmd_build)

    def scenario_command(name, help_text, func, writes=True, out_required=True, aliases=()):
        sub = commands.add_parser(name, help=help_text, description=help_text, aliases=list(aliases))
        add_scenario_argument(sub)
        if writes:
            sub.add_argument("-o", "--out", required=out_required, metavar="OUTDIR",
                             help="output folder (written atomically)")
            sub.add_argument("--force", action="store_true", help="replace an existing OUTDIR")
        sub.set_defaults(func=func)
        return sub

    scenario_command("similarity", "similarity ratios and the rule-of-thumb initial guess",
                     cmd_similarity, out_required=False)
    simulate = scenario_command("simulate", "fly one candidate design beside the reference: "
                                "J, epsilon, CSV and plots", cmd_simulate)
    simulate.add_argument("--result", metavar="result.json", help="take the design from a result")
    simulate.add_argument("--set", action="append", metavar="NAME=VALUE",
                          help=f"override a design parameter, one of {', '.join(FREE_PARAMETERS)} "
                               "(SI units: kg, m, kg m^2); repeatable")
    optimize = scenario_command("optimize", "similarity start, then SLSQP on the candidate's "
                                "mass properties (alias: optimise)", cmd_optimize, aliases=("optimise",))
    optimize.add_argument("--multistart", type=int, default=0, metavar="N",
                          help="also start from N spread feasible points and report every local optimum")
    optimize.add_argument("--seed", type=int, default=0, help="seed of the spread starts")
    optimize.add_argument("--workers", type=int, default=None,
                          help="threads or processes for parallel gradients (default: the scenario's)")
    optimize.add_argument("--start", choices=("similarity", "box_centre"), default=None,
                          help="override the scenario's start")
    optimize.add_argument("--engine", choices=("auto", "threads", "pool", "dask"), default="auto",
                          help="parallel gradient engine when workers > 1: threads of this process, "
                               "a local process pool or a Dask cluster (see --scheduler); auto "
                               "(default): threads, or a pool when an FMU runs Python")
    optimize.add_argument("--scheduler", metavar="tcp://HOST:PORT", default=None,
                          help="with --engine dask: an existing Dask scheduler (default: a local cluster)")
    optimize.add_argument("--profile", metavar="NAME", default=None,
                          help="a fit against stated noise: also the profile-likelihood 95 %% interval of the "
                               "free parameter NAME (refits on a grid over its bounds)")
    add_robust_arguments(optimize)

    export = commands.add_parser("export-ssp", help="the matching experiment as an SSP 1.0 archive",
                                 description="Write an SSP 1.0 archive: the FMU, the reference and "
                                 "the candidate as two components, their parameters, the experiment.")
    add_scenario_argument(export)
    export.add_argument("-o", "--out", required=True, metavar="NAME.ssp")
    export.add_argument("--result", metavar="result.json", help="candidate design from a result")
    export.add_argument("--set", action="append", metavar="NAME=VALUE",
                        help=f"override a candidate design parameter, one of {', '.join(FREE_PARAMETERS)}; "
                             "repeatable")
    export.add_argument("--experiment", metavar="NAME",
                        help="a scenario with experiments: the one to export (default: each, as "
                             "NAME_<experiment>.ssp when there are several)")
    export.set_defaults(func=cmd_export_ssp)

    from ..aero.cli import add_parser as add_aero
    add_aero(commands)
    from .studies import add_parsers as add_scale
    add_scale(commands)
    add_identify(commands)
    add_verbosity_options(parser)
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        with command_logging(args.verbose, args.quiet):
            log.debug("trajmatch %s", " ".join(sys.argv[1:] if argv is None else map(str, argv)))
            return _run(args)
    finally:
        if argv is None:  # the console command: its exit code is decided, so a Ctrl-C
            ignore_stop_signals()  # during interpreter shutdown must not kill it (-2)
            skip_final_collection()


def skip_final_collection() -> None:
    """Spare the exiting interpreter its last garbage collections, which traverse every
    object left (numpy's, scipy's, the tables'): 0.09 s of the example's command. Freezing
    only exempts the survivors from cyclic collection; atexit handlers and refcount
    finalisation still run, and every output is closed by now."""
    import gc

    gc.freeze()


def _run(args) -> int:
    from ..builds.loop import build_folder_problem
    from ..builds.package import BuildError
    from ..fmi.loop import loop_variable_problem

    try:
        problems = [p for p in (loop_variable_problem(), build_folder_problem()) if p]
        if problems:
            raise InputError("environment", problems)
        return args.func(args)
    except InputError as error:
        log.error("trajmatch %s: bad input:\n%s", args.command, error)
        return EXIT_BAD_INPUT
    except (RunError, BuildError) as error:
        log.error("trajmatch %s: failed: %s", args.command, error)
        return EXIT_FAILED
    except OSError as error:
        log.error("trajmatch %s: failed: %s", args.command, os_error_text(error))
        return EXIT_FAILED
    except KeyboardInterrupt:
        log.error("trajmatch %s: interrupted", args.command)
        return EXIT_INTERRUPTED


if __name__ == "__main__":
    sys.exit(main())
