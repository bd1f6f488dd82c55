"""A small string-keyed registry whose misses name the closest valid key."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Generic, TypeVar

from visreward.errors import UnknownNameError, VisrewardError

T = TypeVar("T")


class Registry(Generic[T]):
    """Maps names to entries of one kind (tasks, rewards, algorithms, architectures).

    >>> r: Registry[int] = Registry("number")
    >>> r.register("one", 1)
    >>> r.get("one")
    1
    """

    def __init__(self, kind: str) -> None:
        self.kind = kind
        self._entries: dict[str, T] = {}

    def register(self, name: str, entry: T, *, overwrite: bool = False) -> None:
        if not name or not isinstance(name, str):
            raise VisrewardError(f"a {self.kind} name must be a non-empty string, got {name!r}")
        if name in self._entries and not overwrite:
            raise VisrewardError(f"{self.kind} {name!r} is already registered")
        self._entries[name] = entry

    def get(self, name: str) -> T:
        try:
            return self._entries[name]
        except KeyError:
            raise UnknownNameError(self.kind, str(name), self._entries) from None

    def names(self) -> list[str]:
        return sorted(self._entries)

    def __contains__(self, name: object) -> bool:
        return name in self._entries

    def __iter__(self) -> Iterator[str]:
        return iter(self.names())

    def __len__(self) -> int:
        return len(self._entries)
