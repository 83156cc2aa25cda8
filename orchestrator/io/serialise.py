"""The one JSON form of results and run parameters: numpy values and paths as plain JSON."""

import json
from pathlib import Path

import numpy as np

from .atomic import write_atomic


def _default(value):
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def to_json(data) -> str:
    """Indented JSON text (nan and inf kept as JSON extensions), newline-terminated."""
    return json.dumps(data, indent=2, default=_default, allow_nan=True) + "\n"


def plain(data):
    """`data` as it reads back from its JSON (tuples as lists, numpy as Python numbers)."""
    return json.loads(json.dumps(data, default=_default))


def write_json(path, data) -> Path:
    """Write `data` as JSON to `path`, atomically."""
    return write_atomic(Path(path), to_json(data))
