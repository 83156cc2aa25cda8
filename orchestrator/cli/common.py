"""What every command shares: exit codes, printing to standard output, -v/-q, logging and
progress on standard error."""

import logging
import sys
from contextlib import contextmanager

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_INTERRUPTED = 0, 1, 2, 130
"""0 ok (complete), 1 the run failed, 2 bad input, 130 interrupted (Ctrl-C)."""


def say(*lines: str) -> None:
    """Print lines to standard output at once."""
    print(*lines, sep="\n", flush=True)


def add_verbosity_arguments(parser) -> None:
    """-v/--verbose and -q/--quiet (one or the other) on one command's parser."""
    chosen = parser.add_mutually_exclusive_group()
    chosen.add_argument("-v", "--verbose", action="store_true",
                        help="debug messages too (every iteration or point), on standard error")
    chosen.add_argument("-q", "--quiet", action="store_true",
                        help="no progress: only warnings and errors (on standard error)")


def add_verbosity_options(parser) -> None:
    """add_verbosity_arguments on every command of `parser` (each leaf of its subcommands)
    that has no -v yet."""
    import argparse

    subcommands = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    if not subcommands:
        if "--verbose" not in parser._option_string_actions:
            add_verbosity_arguments(parser)
        return
    for action in subcommands:
        for sub in {id(p): p for p in action.choices.values()}.values():     # an alias is the same parser
            add_verbosity_options(sub)


class _StandardError(logging.Handler):
    """Records as lines on the current standard error (sys.stderr when emitted), above any
    progress bar drawn there."""

    def emit(self, record: logging.LogRecord) -> None:
        from ..progress import write_line

        try:
            write_line(sys.stderr, self.format(record))
        except Exception:       # logging's rule: a failed record never stops the program
            self.handleError(record)


class _Lines(logging.Formatter):
    """Errors as their message (it names the command), warnings as "warning: ...", information
    as is, debug records with their logger's name."""

    def format(self, record: logging.LogRecord) -> str:
        text = record.getMessage()
        if record.levelno >= logging.ERROR or logging.INFO <= record.levelno < logging.WARNING:
            return text
        if record.levelno >= logging.WARNING:
            return f"warning: {text}"
        return f"debug {record.name}: {text}"


@contextmanager
def command_logging(verbose: bool = False, quiet: bool = False):
    """The "trajmatch" loggers' records on standard error while a command runs: INFO and above
    (DEBUG with verbose, WARNING with quiet), on the command's own handler (the root logger and
    the caller's handlers are left alone); removed after, so main() can run again in one process."""
    logger = logging.getLogger("trajmatch")
    handler = _StandardError()
    handler.setFormatter(_Lines())
    before = logger.level, logger.propagate
    logger.setLevel(logging.DEBUG if verbose else logging.WARNING if quiet else logging.INFO)
    logger.propagate = False
    logger.addHandler(handler)
    try:
        yield logger
    finally:
        logger.removeHandler(handler)
        logger.setLevel(before[0])
        logger.propagate = before[1]


def progress_tracker(args, task: str, total: int | None, unit: str = "it"):
    """A Tracker (orchestrator.progress) on standard error for a command: a bar on a terminal,
    plain lines otherwise, nothing with -q."""
    from ..progress import Silent, Tracker, sink_for

    return Tracker(task, total, Silent() if getattr(args, "quiet", False) else sink_for(True, sys.stderr, unit))


def check_options(source: str = "command line", spell=None, **options) -> None:
    """Run options (workers, multistart, seed, samples, grid, cut_points, robust...; None: not
    given) within the stated limits of orchestrator.limits, the API's check; InputError naming
    each option as spell(keyword) (default: its --flag) otherwise."""
    from ..errors import InputError
    from ..limits import flag, option_problems

    problems = option_problems(options, spell or flag)
    if problems:
        raise InputError(source, problems)


def add_scenario_argument(parser) -> None:
    """The SCENARIO.yaml argument and the --fmu choice every scenario command takes."""
    parser.add_argument("scenario", metavar="SCENARIO.yaml")
    parser.add_argument("--fmu", metavar="native|native3|python|PATH", default=None,
                        help="the FMU to fly: native (build/RV6DOF_native.fmu, FMI 2.0), native3 "
                             "(build/RV6DOF_native3.fmu, FMI 3.0), python (build/RV6DOF.fmu) or an FMU "
                             "file; default: the scenario's scenario.fmu (native when absent)")


def load_scenario_of(args):
    """The scenario of args.scenario, with the FMU that --fmu names, if given."""
    from dataclasses import replace
    from pathlib import Path

    from ..builds.prepare import fmu_file_problem
    from ..config.scenario import load_scenario
    from ..errors import InputError
    from ..paths import FMU_KINDS, fmu_path

    scenario = load_scenario(args.scenario)
    if getattr(args, "fmu", None):
        path = fmu_path(args.fmu, Path.cwd())
        problem = None if args.fmu in FMU_KINDS else fmu_file_problem(path)
        if problem:
            raise InputError("command line", [f"--fmu {args.fmu}: {problem}"])
        scenario = replace(scenario, fmu=path)
    return scenario


def input_files(args, scenario=None) -> list:
    """The files a command reads (its scenario and every file the scenario names, a
    --result); --force never replaces a folder holding one."""
    given = [path for path in (getattr(args, "scenario", None), getattr(args, "result", None)) if path]
    return given + list(scenario.inputs if scenario is not None else ())


def design_from(args, scenario) -> dict:
    """Candidate design: the vehicle's, then --result's parameters, then --set overrides;
    InputError (exit 2) for a design that cannot be a vehicle."""
    from ..config.design import parse_design_assignments, read_result_design
    from ..config.parameters import mass_property_problems
    from ..errors import InputError

    design = scenario.design(scenario.objective.candidate)
    if getattr(args, "result", None):
        design.update(read_result_design(args.result))
    design.update(parse_design_assignments(getattr(args, "set", None), "--set"))
    problems = mass_property_problems(design)
    if problems:
        raise InputError("command line", [f"design {name}: {reason}" for name, reason in problems])
    return design
