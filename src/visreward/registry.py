"""A small string-keyed registry whose misses name the closest valid key."""

from __future__ import annotations

import sys
from collections.abc import Iterator
from contextlib import contextmanager
from types import FrameType
from typing import Generic, TypeVar

from visreward.errors import UnknownNameError, VisrewardError

T = TypeVar("T")

_RECORDERS: list[list[tuple[str, str]]] = []


@contextmanager
def recording() -> Iterator[list[tuple[str, str]]]:
    """Collect ``(kind, name)`` of every entry registered, in any registry, inside the block
    (what a plugin registered, for its provenance), leaving out visreward's built-in entries,
    which a plugin's first import of e.g. ``visreward.tasks`` registers."""
    out: list[tuple[str, str]] = []
    _RECORDERS.append(out)
    try:
        yield out
    finally:
        assert _RECORDERS[-1] is out
        _RECORDERS.pop()


def _builtin_registration() -> bool:
    """Whether the module-level code that this registration runs in is visreward's own
    (its built-in entries, registered when the module is first imported)."""
    frame: FrameType | None = sys._getframe(2)
    while frame is not None and frame.f_code.co_name != "<module>":
        frame = frame.f_back
    name = str(frame.f_globals.get("__name__", "")) if frame is not None else ""
    return name == "visreward" or name.startswith("visreward.")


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
        if _RECORDERS and not _builtin_registration():
            for rec in _RECORDERS:
                rec.append((self.kind, name))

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
