"""What every command shares: exit codes and printing to standard output."""

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_INTERRUPTED = 0, 1, 2, 130
"""0 ok (complete), 1 the run failed, 2 bad input, 130 interrupted (Ctrl-C)."""


def say(*lines: str) -> None:
    """Print lines to standard output at once."""
    print(*lines, sep="\n", flush=True)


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

    from ..config.scenario import load_scenario
    from ..errors import InputError
    from ..fmi.prepare import fmu_file_problem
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
