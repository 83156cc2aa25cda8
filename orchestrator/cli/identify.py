"""`trajmatch identify` and the --robust options of `trajmatch optimize`: argparse and printing.

Registered by orchestrator.cli.app. Computing lives in orchestrator.jobs and
orchestrator.studies.
"""

from .common import (
    EXIT_FAILED,
    EXIT_INTERRUPTED,
    EXIT_OK,
    add_scenario_argument,
    design_from,
    input_files,
    load_scenario_of,
    say,
)


def add_parser(commands) -> None:
    _at_a_design(commands, "identify", cmd_identify,
                 "identifiability of a design: sensitivities, Fisher information, Cramer-Rao bounds, flat directions",
                 "At --result's design (or the candidate's): central-difference sensitivities of every weighted "
                 "channel to every free parameter (2n + 1 trajectories), the Fisher information matrix, its "
                 "eigenvalues and condition number, the correlations, Cramer-Rao bounds for objective.noise (or "
                 "the residuals), and the flat directions.",
                 "identifiability.json and the sensitivity trajectories")
    _at_a_design(commands, "rank-flights", cmd_rank_flights,
                 "rank the scenario's candidate flights (flight_design:) by how much each would shrink the "
                 "Cramer-Rao bounds",
                 "At --result's design (or the candidate's): the Fisher matrix of the scenario's experiments and "
                 "of each candidate flight of its flight_design: section (2n + 1 trajectories each), and the "
                 "candidates ranked by how much each, added, shrinks the chosen parameters' Cramer-Rao bounds "
                 "(A- or D-optimal).",
                 "flight_design.json and report.html")


def _at_a_design(commands, name: str, func, help_text: str, description: str, written: str) -> None:
    """A command that analyses one design: SCENARIO, --result, -o OUTDIR (`written` there), --force."""
    command = commands.add_parser(name, help=help_text, description=description)
    add_scenario_argument(command)
    command.add_argument("--result", metavar="result.json", help="the design (default: the candidate's)")
    command.add_argument("-o", "--out", metavar="OUTDIR", help=f"write {written} here (atomically)")
    command.add_argument("--force", action="store_true", help="replace an existing OUTDIR")
    command.set_defaults(func=func)


def add_robust_arguments(optimize) -> None:
    optimize.add_argument("--robust", type=int, default=None, metavar="N",
                          help="after the nominal optimum, minimise the mean cost over N dispersed cases "
                               "of the scenario's robustness: block (common random numbers)")
    optimize.add_argument("--robust-k", type=float, default=0.0, metavar="K",
                          help="with --robust: minimise mean + K std (default 0)")
    optimize.add_argument("--robust-check", type=int, default=None, metavar="M",
                          help="with --robust: fresh cases comparing both optima (default: robustness.samples)")


def cmd_identify(args) -> int:
    """The report at a design. Its 2 n + 1 flights are few: SIGINT/SIGTERM are recorded
    (never raised inside an FMU) and honoured when they are done (exit 130/143)."""
    from ..jobs import identify_job
    from ..report.identifiability import identifiability_report
    from ..runtime.interrupt import stop_on_signals

    with stop_on_signals() as stop:
        scenario = load_scenario_of(args)
        design = design_from(args, scenario)
        if scenario.experiments:
            return _identify_experiments(args, scenario, design, stop)
        if args.out:
            from ..io.atomic import write_atomic
            from ..io.output_folder import OutputFolder

            with OutputFolder(args.out, args.force, input_files(args, scenario)) as out:
                summary = identify_job(scenario, design, out, should_stop=stop)
                report = identifiability_report(summary["identifiability"], centre_reused=False)
                write_atomic(out.file("identifiability.txt"), report + "\n")
        else:
            summary = identify_job(scenario, design, should_stop=stop)
            report = identifiability_report(summary["identifiability"], centre_reused=False)
        say("design: " + ", ".join(f"{k} = {v:.6g}" for k, v in design.items()), report)
        if args.out:
            say(f"wrote {args.out}")
    if summary["status"] == "interrupted":        # as identifiability.json records it
        return stop.exit_code if stop.requested else EXIT_INTERRUPTED
    return EXIT_OK


def _identify_experiments(args, scenario, design: dict, stop) -> int:
    """identify for a scenario with experiments (orchestrator.jobs.identify_job): the bounds table."""
    from ..jobs import identify_job
    from ..report.text import fit_table

    if args.out:
        from ..io.output_folder import OutputFolder

        with OutputFolder(args.out, args.force, input_files(args, scenario)) as out:
            summary = identify_job(scenario, design, out, should_stop=stop)
    else:
        summary = identify_job(scenario, design, should_stop=stop)
    say(fit_table(summary, "value"))
    if args.out:
        say(f"wrote {args.out}")
    if summary["status"] == "interrupted":
        return stop.exit_code if stop.requested else EXIT_INTERRUPTED
    return EXIT_OK if summary["status"] == "complete" else EXIT_FAILED


def cmd_rank_flights(args) -> int:
    """The ranking at a design; SIGINT/SIGTERM honoured when it is done, as identify's."""
    from ..jobs import rank_flights_job
    from ..report.text import flight_ranking_table
    from ..runtime.interrupt import stop_on_signals

    with stop_on_signals() as stop:
        scenario = load_scenario_of(args)
        design = design_from(args, scenario)
        if args.out:
            from ..io.output_folder import OutputFolder

            with OutputFolder(args.out, args.force, input_files(args, scenario)) as out:
                summary = rank_flights_job(scenario, design, out, should_stop=stop)
        else:
            summary = rank_flights_job(scenario, design, should_stop=stop)
        if summary["status"] == "failed":
            say(f"rank-flights: {summary['message']}")
        else:
            say(f"candidate flights like {summary['like']}, {summary['criterion']}-optimal for "
                f"{', '.join(summary['parameters'])} ({summary['trajectories']} trajectories):",
                flight_ranking_table(summary))
        if args.out:
            say(f"wrote {args.out}")
    if summary["status"] == "interrupted":
        return stop.exit_code if stop.requested else EXIT_INTERRUPTED
    return EXIT_OK if summary["status"] == "complete" else EXIT_FAILED


def optimize_reports(summary: dict) -> list[str]:
    """The lines optimize prints after Table 3: passes, identifiability, robust comparison."""
    from ..report.identifiability import identifiability_report, passes_report, robust_report

    lines = [f"weighting: {summary['weighting']['description']}"]
    if "output_error" in summary:
        lines.append(passes_report(summary["output_error"]))
    identifiability = summary["identifiability"]
    lines += ["", f"identifiability: {identifiability['skipped']}" if "skipped" in identifiability
              else identifiability_report(identifiability)]
    if "robust" in summary:
        lines += ["", robust_report(summary["robust"])]
    return lines
