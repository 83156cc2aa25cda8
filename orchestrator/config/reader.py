"""Checked reading of parsed YAML: every problem is collected with its key path.

Used by orchestrator.config; nothing here knows the scenario's meaning.
"""

import math
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Any

import yaml

from ..errors import SHOWN_CHARACTERS, InputError, shown
from ..io.input_file import input_file_problem, read_input_bytes, resolve_input

MISSING = object()


MAX_INPUT_BYTES = 1_000_000
"""Largest scenario, vehicle or result file read (1 MB): larger is refused before parsing."""


def read_input_text(path) -> str:
    """A user's input file as UTF-8 text, at most MAX_INPUT_BYTES (orchestrator.io.input_file:
    a regular file only, so a FIFO or a device is refused at once); InputError otherwise."""
    data = read_input_bytes(path, MAX_INPUT_BYTES)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as error:
        raise InputError(path, [f"cannot read: not UTF-8 text ({error.reason} at byte {error.start})"]) from None


def load_yaml(path: Path) -> dict:
    """The safe YAML of a mapping file, no key given twice; InputError naming the file otherwise."""
    text = read_input_text(path)
    loader = yaml.SafeLoader(text)
    try:
        node = loader.get_single_node()
        duplicates = duplicate_keys(node) if node is not None else []
        if duplicates:
            raise InputError(path, duplicates)
        data = loader.construct_document(node) if node is not None else None
    except yaml.YAMLError as error:
        raise InputError(path, [f"not valid YAML: {error}".replace("\n", " ")]) from None
    finally:
        loader.dispose()
    if not isinstance(data, dict):
        raise InputError(path, ["top level must be a mapping of keys"])
    return data


_MERGE = "tag:yaml.org,2002:merge"


def duplicate_keys(root: yaml.Node) -> list[str]:
    """'key.path: given twice (lines A and B)' for each key repeated in one mapping, at any
    level (plain YAML keeps the last silently). Each node is visited once, so aliases
    cost nothing; keys merged in with << may be overridden, as YAML allows."""
    found, visited = [], set()
    queue: list[tuple[yaml.Node, str]] = [(root, "")]
    for node, path in queue:
        if id(node) in visited:
            continue
        visited.add(id(node))
        if isinstance(node, yaml.SequenceNode):
            queue += [(item, f"{path}[{i}]") for i, item in enumerate(node.value)]
        elif isinstance(node, yaml.MappingNode):
            lines: dict[tuple[str, str], int] = {}
            for key, value in node.value:
                if key.tag == _MERGE:
                    queue.append((value, path))
                    continue
                name = key.value if isinstance(key, yaml.ScalarNode) else shown(key.value)
                name = name if len(name) <= SHOWN_CHARACTERS else shown(name)
                where = f"{path}.{name}" if path else name
                line, identity = key.start_mark.line + 1, (key.tag, str(key.value))
                if identity in lines:
                    found.append(f"{where}: key given twice (lines {lines[identity]} and {line}); "
                                 "keep one")
                lines.setdefault(identity, line)
                queue.append((value, where))
    return found


def _yaml11_float(value):
    """PyYAML (YAML 1.1) reads 1.0e3 as a string; accept it as the number it spells."""
    if isinstance(value, str):
        try:
            return float(value)
        except ValueError:
            return value
    return value


class Reader:
    """Typed getters over nested dicts that record problems instead of raising."""

    def __init__(self, source: Path):
        self.source = Path(source)
        self.problems: list[str] = []
        self.files: list[Path] = [self.source]   # every file path read here: the run's inputs

    def problem(self, path: str, text: str) -> None:
        self.problems.append(f"{path}: {text}")

    def raise_if_any(self) -> None:
        if self.problems:
            raise InputError(self.source.name, self.problems)

    def section(self, data, key: str, path: str, required: bool = True) -> dict:
        value = data.get(key, MISSING) if isinstance(data, dict) else MISSING
        if value is MISSING or value is None:
            if required:
                self.problem(path, "missing")
            return {}
        if not isinstance(value, dict):
            self.problem(path, f"{shown(value)} must be a mapping")
            return {}
        return value

    def unknown(self, data: dict, allowed, path: str) -> None:
        for key in data:
            if key not in allowed:
                name = key if isinstance(key, str) and len(key) <= SHOWN_CHARACTERS else shown(key)
                where = f"{path}.{name}" if path else name
                self.problem(where, f"unknown key (allowed: {', '.join(sorted(allowed))})")

    def mappings(self, entries: Iterable, path: str, allowed) -> Iterator[tuple[int, str, dict]]:
        """(index, key path `path[i]`, entry) of each mapping in the list `entries`, its unknown keys
        reported; an entry that is no mapping is reported and passed over."""
        for i, entry in enumerate(entries):
            where = f"{path}[{i}]"
            if not isinstance(entry, dict):
                self.problem(where, f"{shown(entry)} must be a mapping")
                continue
            self.unknown(entry, allowed, where)
            yield i, where, entry

    def number(self, data, key: str, path: str, default=MISSING, *, gt=None, ge=None,
               le=None, lt=None) -> Any:
        """A finite float (nan when bad); None only when the default is None and the key absent."""
        value = data.get(key, default) if isinstance(data, dict) else default
        if value is MISSING:
            self.problem(path, "missing")
            return math.nan
        if value is None and default is None:
            return None
        value = _yaml11_float(value)
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            self.problem(path, f"{shown(value)} must be a finite number")
            return math.nan
        for bound, ok, text in ((gt, lambda b: value > b, "> "), (ge, lambda b: value >= b, ">= "),
                                (lt, lambda b: value < b, "< "), (le, lambda b: value <= b, "<= ")):
            if bound is not None and not ok(bound):
                self.problem(path, f"{shown(value)} must be {text}{shown(bound)}")
        return float(value)

    def integer(self, data, key: str, path: str, default=MISSING, *, ge=None, le=None) -> int:
        value = data.get(key, default) if isinstance(data, dict) else default
        if value is MISSING:
            self.problem(path, "missing")
            return 0
        if isinstance(value, bool) or not isinstance(value, int):
            self.problem(path, f"{shown(value)} must be a whole number")
            return 0
        if ge is not None and value < ge:
            self.problem(path, f"{shown(value)} must be >= {ge}")
        if le is not None and value > le:
            self.problem(path, f"{shown(value)} must be <= {le:,} (the stated limit)")
        return value

    def string(self, data, key: str, path: str, default=MISSING, choices=None) -> str:
        value = data.get(key, default) if isinstance(data, dict) else default
        if value is MISSING:
            self.problem(path, "missing")
            return ""
        if not isinstance(value, str):
            self.problem(path, f"{shown(value)} must be a string")
            return ""
        if choices is not None and value not in choices:
            self.problem(path, f"{shown(value)} must be one of {', '.join(choices)}")
        return value

    def boolean(self, data, key: str, path: str, default=MISSING) -> bool:
        value = data.get(key, default) if isinstance(data, dict) else default
        if value is MISSING:
            self.problem(path, "missing")
            return False
        if not isinstance(value, bool):
            self.problem(path, f"{shown(value)} must be true or false")
            return False
        return value

    def path(self, data, key: str, path: str, base: Path, default=MISSING, must_exist=True) -> Path:
        """A file path; relative paths resolve against `base` (the YAML file's folder)."""
        text = self.string(data, key, path, default)
        if not text:
            return Path()
        resolved, problem = resolve_input(base / text)
        if problem is None and must_exist:
            problem = input_file_problem(resolved)
        if problem is not None:
            self.problem(path, f"{shown(text)}: {problem}")
        self.files.append(resolved)
        return resolved
