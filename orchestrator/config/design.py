"""Designs given on the command line: NAME=VALUE assignments (--set, --fix) and --result files.

A design holds values of the vehicle FMU's Real parameters (rv6dof.interface), one each: the
design parameters and any other one a scenario may free (optimization.free), and a file
reference's sensor error terms (bias_q@flight); design_name_problem is the one rule for the
names either gives.
"""

import json
import math
import re
from pathlib import Path

from rv6dof.interface import REAL_PARAMETERS

from ..errors import SHOWN_CHARACTERS, InputError, shown
from .experiments import SENSOR_TERMS, TIME_OFFSET
from .parameters import DESIGN_PARAMETERS, FREE_PARAMETERS, mass_property_problems
from .reader import read_input_text

_FMU_PARAMETERS = frozenset(v.name for v in REAL_PARAMETERS)
SENSOR_NAME = re.compile(rf"({'|'.join(SENSOR_TERMS)})_[A-Za-z_][A-Za-z0-9_]*|{TIME_OFFSET}")
"""A sensor error term's name (orchestrator.config.experiments): bias_<output>, scale_<output>, time_offset."""


SEPARATOR = "@"
"""Between a free parameter's name and its experiment's: q0@entry_20 is entry_20's own q0
(optimization.per_experiment, a file reference's sensor error terms); a name without it is shared."""


def free_name(base: str, experiment: str | None = None) -> str:
    """The free parameter `base` of `experiment` (None: shared by every experiment)."""
    return base if experiment is None else f"{base}{SEPARATOR}{experiment}"


def split_free(name: str) -> tuple[str, str | None]:
    """(base, experiment) of a free parameter's name; experiment None for a shared one."""
    base, at, experiment = name.partition(SEPARATOR)
    return (base, experiment) if at else (base, None)


def is_shared(name: str) -> bool:
    """A free parameter every experiment flies with one value (no experiment of its own)."""
    return split_free(name)[1] is None


def design_name_problem(name: str) -> str | None:
    """Why a design cannot hold a value named `name`, or None: it must be one of the vehicle FMU's
    Real parameters (a per-experiment free parameter p@experiment is one experiment's value of p)."""
    if name in FREE_PARAMETERS or name in _FMU_PARAMETERS:
        return None
    base, experiment = split_free(name)
    if experiment and SENSOR_NAME.fullmatch(base):
        return None         # a file reference's sensor error term (its scenario says whether it has it)
    if experiment and base in _FMU_PARAMETERS:
        return (f"{shown(name)} is the value of {base} in experiment {shown(experiment)} "
                f"(optimization.per_experiment); a design holds one value of {base}, and the vehicle FMU has "
                f"no parameter {shown(name)}")
    return (f"{shown(name)} is not one of {', '.join(FREE_PARAMETERS)} nor another Real parameter of the "
            "vehicle FMU")


def parse_design_assignments(items, option: str) -> dict:
    """Command-line design values: ['m=14.9,x_cm=0.02', 'Ixx=0.6'] -> {'m': 14.9, ...}.

    Every problem is reported at once (InputError naming the option and the item).
    """
    values, problems = {}, []
    for item in items or []:
        for part in filter(None, (p.strip() for p in item.split(","))):
            name, _, text = part.partition("=")
            problem = design_name_problem(name)
            if problem:
                problems.append(f"{option} {part}: {problem}")
                continue
            try:
                value = float(text)
            except ValueError:
                problems.append(f"{option} {part}: {shown(text)} is not a number")
                continue
            if not math.isfinite(value):
                problems.append(f"{option} {part}: must be finite")
                continue
            values[name] = value
    if problems:
        raise InputError("command line", problems)
    return values


def read_result_design(path) -> dict:
    """The design (m, x_cm, Ixx, I and any other free parameter) of a trajmatch result.json
    (optimize: parameters; simulate: design); each name by design_name_problem's rule, the
    values by mass_property_problems' (the FMU's limits, the mass properties)."""
    path = Path(path)
    text = read_input_text(path)
    try:
        data = json.loads(text)
        key = "parameters" if data.get("parameters") else "design"
        parameters = data.get(key)
        design = {k: float(parameters[k]) for k in DESIGN_PARAMETERS}
        design.update({k: float(v) for k, v in parameters.items() if k not in design})  # any free parameter
    except (ValueError, KeyError, TypeError, AttributeError, RecursionError) as error:
        raise InputError(path, [f"parameters: not a trajmatch result.json ({_cut(str(error))})"]) from None
    bad = [f"{key}.{_cut(k)}: {problem}" for k in design if (problem := design_name_problem(k))]
    bad += [f"{key}.{k}: {v!r} must be finite" for k, v in design.items() if not math.isfinite(v)]
    if not bad:     # its values by the design rules, as every design's
        bad = [f"{key}.{k}: {reason}" for k, reason in mass_property_problems(design)]
    if bad:
        raise InputError(path, bad)
    return design


def _cut(text: str) -> str:
    """A key or reason for a message, at most SHOWN_CHARACTERS long."""
    return text if len(text) <= SHOWN_CHARACTERS else text[:SHOWN_CHARACTERS - 3] + "..."
