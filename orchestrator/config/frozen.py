"""A read-only mapping for the tables of a loaded scenario (bounds, FMU defaults).

A Scenario is a frozen dataclass, but a dict inside it could still be changed after
the load checked it (bounds set to lower > upper). FrozenDict refuses every write
(TypeError) and, unlike types.MappingProxyType, pickles, so a scenario still travels
to pool and Dask workers.
"""

from collections.abc import Iterator, Mapping
from typing import Any


class FrozenDict(Mapping):
    """A mapping that cannot be changed once made."""

    __slots__ = ("_data",)
    _data: dict

    def __init__(self, data: Mapping | None = None):
        object.__setattr__(self, "_data", dict(data or {}))

    def __getitem__(self, key) -> Any:
        return self._data[key]

    def __iter__(self) -> Iterator:
        return iter(self._data)

    def __len__(self) -> int:
        return len(self._data)

    def __repr__(self) -> str:
        return f"FrozenDict({self._data!r})"

    def __setattr__(self, name, value):
        raise TypeError("FrozenDict cannot be changed")

    def __reduce__(self):
        return (FrozenDict, (self._data,))
