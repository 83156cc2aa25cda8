"""Designs given on the command line: NAME=VALUE assignments (--set, --fix) and --result files."""

import json
import math
from pathlib import Path

from ..errors import InputError
from .parameters import DESIGN_PARAMETERS


def parse_design_assignments(items, option: str) -> dict:
    """Command-line design values: ['m=14.9,x_cm=0.02', 'Ixx=0.6'] -> {'m': 14.9, ...}.

    Every problem is reported at once (InputError naming the option and the item).
    """
    values, problems = {}, []
    for item in items or []:
        for part in filter(None, (p.strip() for p in item.split(","))):
            name, _, text = part.partition("=")
            if name not in DESIGN_PARAMETERS:
                problems.append(f"{option} {part}: {name!r} is not one of {', '.join(DESIGN_PARAMETERS)}")
                continue
            try:
                value = float(text)
            except ValueError:
                problems.append(f"{option} {part}: {text!r} is not a number")
                continue
            if not math.isfinite(value):
                problems.append(f"{option} {part}: must be finite")
                continue
            values[name] = value
    if problems:
        raise InputError("command line", problems)
    return values


def read_result_design(path) -> dict:
    """The design (m, x_cm, Ixx, I) of a trajmatch result.json (optimize: parameters; simulate: design)."""
    path = Path(path)
    try:
        data = json.loads(path.read_text())
        parameters = data.get("parameters") or data.get("design")
        return {k: float(parameters[k]) for k in DESIGN_PARAMETERS}
    except FileNotFoundError:
        raise InputError(path, ["file not found"]) from None
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as error:
        raise InputError(path, [f"parameters: not a trajmatch result.json ({error})"]) from None
