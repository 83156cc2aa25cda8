"""The one JSON form of results and run parameters: numpy values and paths as plain JSON,
strict (RFC 8259: no NaN or Infinity, which strict parsers reject).

A value that is not finite (a failed run's J, an infinite epsilon) is written as null, and
the top-level object lists it in NON_FINITE: {JSON pointer (RFC 6901): "nan" | "inf" | "-inf"},
e.g. {"/J": "nan", "/J_channels/u": "nan"}. Reading back, `restore_non_finite` puts them back.
"""

import json
import math
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from .atomic import write_atomic

NON_FINITE = "non_finite"
"""The top-level key that lists the non-finite values written as null."""


def _default(value):
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, Path):
        return str(value)
    if isinstance(value, Mapping):               # a read-only mapping (config.frozen.FrozenDict)
        return dict(value)
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def _pointer_part(key) -> str:
    return str(key).replace("~", "~0").replace("/", "~1")


def _finite(data, pointer: str, found: dict):
    """`data` with every non-finite float as None; found[pointer] = 'nan' | 'inf' | '-inf'."""
    if isinstance(data, float) and not math.isfinite(data):
        found[pointer] = "nan" if math.isnan(data) else ("inf" if data > 0 else "-inf")
        return None
    if isinstance(data, dict):
        return {k: _finite(v, f"{pointer}/{_pointer_part(k)}", found) for k, v in data.items()}
    if isinstance(data, list):
        return [_finite(v, f"{pointer}/{i}", found) for i, v in enumerate(data)]
    return data


def strict(data):
    """`data` as strict JSON values: numpy and paths plain, non-finite floats None and (for an
    object) listed under NON_FINITE."""
    found: dict[str, str] = {}
    cleaned = _finite(json.loads(json.dumps(data, default=_default)), "", found)
    if isinstance(cleaned, dict):
        cleaned.pop(NON_FINITE, None)
        if found:
            cleaned[NON_FINITE] = found
    elif found:
        raise ValueError(f"non-finite values at {', '.join(found)} of a JSON document that is not an object")
    return cleaned


def to_json(data) -> str:
    """Indented strict JSON text, newline-terminated."""
    return json.dumps(strict(data), indent=2, allow_nan=False) + "\n"


def restore_non_finite(document: dict) -> dict:
    """A document read back with its NON_FINITE values restored (nan, inf, -inf floats)."""
    for pointer, kind in (document.get(NON_FINITE) or {}).items():
        *parents, last = [p.replace("~1", "/").replace("~0", "~") for p in pointer.split("/")[1:]]
        node = document
        for part in parents:
            node = node[int(part)] if isinstance(node, list) else node[part]
        node[int(last) if isinstance(node, list) else last] = float(kind)
    return document


def plain(data):
    """`data` as it reads back from its JSON (tuples as lists, numpy as Python numbers)."""
    return json.loads(json.dumps(data, default=_default))


def write_json(path, data) -> Path:
    """Write `data` as strict JSON to `path`, atomically."""
    return write_atomic(Path(path), to_json(data))
