"""One writer per folder: an exclusive lock file that names its holder.

A :class:`FolderLock` is an advisory ``flock`` on ``<folder>/<name>``. The kernel drops it
when the holding process dies, by ``kill -9`` too, so a lock left by a dead process is
taken over by the next process that asks; no pid guessing is needed. On NFS, Linux maps
``flock`` to byte-range locks that the server arbitrates, so the lock also holds between
the nodes of a cluster that share the study folder.

The file records the holder (pid, host, user, start time, command), so that a refusal can
name it. Locks are re-entrant within a process: a run locked by the study's unit of work
can call the training function, which locks the same run folder again.
"""

from __future__ import annotations

import fcntl
import json
import os
import sys
import time
from pathlib import Path
from types import TracebackType
from typing import Any

from visreward.errors import VisrewardError


class LockedError(VisrewardError):
    """The folder is being written by another process (named in the message)."""

    def __init__(self, what: str, path: Path, holder: dict[str, Any]) -> None:
        who = (
            f"process {holder.get('pid', '?')} on {holder.get('host', '?')} "
            f"(user {holder.get('user', '?')}, since {holder.get('since', '?')})"
            if holder
            else "another process"
        )
        super().__init__(
            f"{what} {str(path.parent)!r} is in use by {who}; wait for it to finish or stop "
            f"it (lock file {str(path)!r})"
        )
        self.holder = holder


_HELD: dict[str, tuple[int, int]] = {}
"""Locks this process holds: real path -> (fd, depth)."""


def holder_info() -> dict[str, Any]:
    """Who this process is: pid, host, user, start time, command."""
    from visreward.provenance import origin

    return {
        "pid": os.getpid(),
        **origin(),
        "since": time.strftime("%Y-%m-%d %H:%M:%S"),
        "command": " ".join(sys.argv),
    }


def read_holder(path: Path) -> dict[str, Any]:
    try:
        d = json.loads(path.read_text() or "{}")
        return d if isinstance(d, dict) else {}
    except (OSError, ValueError):
        return {}


class FolderLock:
    """``with FolderLock(folder, "study folder"):`` one writer at a time.

    Args:
        folder: the folder to guard (made if missing).
        what: how the error names it ("study folder", "run folder").
        name: the lock file's name inside ``folder``.
        wait: seconds to wait for a busy lock before :class:`LockedError` (0: refuse now).
    """

    def __init__(
        self, folder: str | Path, what: str = "folder", name: str = ".lock", wait: float = 0
    ) -> None:
        self.path = Path(folder) / name
        self.what, self.wait = what, wait
        self._key = ""

    def acquire(self) -> FolderLock:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        key = os.path.realpath(self.path)
        if key in _HELD:
            fd, depth = _HELD[key]
            _HELD[key] = (fd, depth + 1)
            self._key = key
            return self
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        deadline = time.monotonic() + self.wait
        while True:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                break
            except BlockingIOError:
                if time.monotonic() >= deadline:
                    os.close(fd)
                    raise LockedError(self.what, self.path, read_holder(self.path)) from None
                time.sleep(0.5)
        os.ftruncate(fd, 0)
        os.pwrite(fd, json.dumps(holder_info()).encode(), 0)
        _HELD[key] = (fd, 1)
        self._key = key
        return self

    def release(self) -> None:
        if not self._key or self._key not in _HELD:
            return
        fd, depth = _HELD[self._key]
        if depth > 1:
            _HELD[self._key] = (fd, depth - 1)
        else:
            del _HELD[self._key]
            os.ftruncate(fd, 0)  # no holder named once released
            fcntl.flock(fd, fcntl.LOCK_UN)
            os.close(fd)
        self._key = ""

    def __enter__(self) -> FolderLock:
        return self if self._key else self.acquire()  # `with lock.acquire():` holds it once

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.release()
