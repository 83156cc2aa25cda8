"""The FMU a run flies: one of the project's builds (rebuilt when stale) or a given file."""

from pathlib import Path

from fmpy import read_model_description

from ..errors import InputError
from .products import BY_PATH, ensure


def prepare_fmu(fmu: Path, source: str) -> Path:
    """A scenario's FMU, built first when it is one of the project's and stale.

    source: the scenario file's name, for the error when the file is missing.
    """
    resolved = Path(fmu).resolve()
    product = BY_PATH.get(resolved)
    if product is not None and product.vehicle:   # the vehicle FMUs a scenario names
        return ensure(product).path
    problem = fmu_file_problem(resolved)
    if problem:
        raise InputError(source, [f"scenario.fmu: {fmu}: {problem}"])
    return resolved


def fmu_file_problem(path: Path) -> str | None:
    """Why `path` is not an FMU file a run can open (missing, not a zip archive, no readable
    modelDescription.xml, no co-simulation), or None. Either is the user's input, so both
    are bad input (exit 2), not a failed run."""
    if not Path(path).is_file():
        return "not found"
    try:
        description = read_model_description(str(path))
    except Exception as error:  # fmpy raises several types for a bad archive
        return f"not a readable FMU ({error})".replace("\n", " ")
    if description.coSimulation is None:
        return "not a co-simulation FMU (no CoSimulation element in its modelDescription.xml)"
    return None
