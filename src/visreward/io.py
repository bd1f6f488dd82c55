"""Durable file writes: every file the package writes goes through here.

The rule, in one place: write into a uniquely named temporary file (or folder) beside the
target, ``fsync`` it, rename it into place, then ``fsync`` the parent folder. A reader then
sees either the old file or the whole new one, never a half-written one, even after a
``kill -9`` or a power loss, and two processes writing the same target never rename each
other's half-written file into place (the temporary names are unique).

>>> import tempfile, pathlib
>>> d = pathlib.Path(tempfile.mkdtemp())
>>> write_json_atomic(d / "x.json", {"a": 1})
>>> (d / "x.json").read_text().split()
['{', '"a":', '1', '}']
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

TMP_MARK = ".tmp"
"""Every temporary name contains this (so a test can look for leftovers)."""


def _umask() -> int:
    umask = os.umask(0)
    os.umask(umask)
    return umask


def _mode() -> int:
    return 0o666 & ~_umask()


def fsync_path(path: Path) -> None:
    """``fsync`` a file or a folder (a folder's entry list: makes a rename in it durable)."""
    flags = os.O_RDONLY | (os.O_DIRECTORY if path.is_dir() else 0)
    try:
        fd = os.open(path, flags)
    except OSError:  # e.g. a folder that cannot be opened on this platform
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


@contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path`` (same suffix, so writers that pick a format
    by suffix work); on a clean exit it is fsynced and renamed onto ``path``, on an error
    removed.

    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "a.txt"
    >>> with atomic_path(p) as tmp:
    ...     _ = tmp.write_text("hi")
    >>> p.read_text()
    'hi'
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, name = tempfile.mkstemp(
        prefix=f".{path.name}.", suffix=f"{TMP_MARK}{path.suffix}", dir=path.parent
    )
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        os.chmod(tmp, _mode())  # mkstemp makes 0600; results are shared
        fsync_path(tmp)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    fsync_path(path.parent)


@contextmanager
def atomic_dir(path: str | Path) -> Iterator[Path]:
    """Yield a temporary folder beside ``path``; on a clean exit every file in it and the
    folder itself are fsynced and it is renamed onto ``path`` as a whole (``path`` must not
    exist), on an error removed. For multi-file units such as a checkpoint."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{path.name}.", suffix=TMP_MARK, dir=path.parent))
    try:
        yield tmp
        for f in tmp.rglob("*"):
            if f.is_file():
                fsync_path(f)
        os.chmod(tmp, 0o777 & ~_umask())  # mkdtemp makes 0700
        fsync_path(tmp)
        os.rename(tmp, path)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    fsync_path(path.parent)


def remove_leftovers(folder: str | Path, skip: tuple[str, ...] = ()) -> list[Path]:
    """Remove the temporary files and folders that a killed writer left anywhere under
    ``folder`` (names ``.<target>.<random>.tmp...``, as :func:`atomic_path` and
    :func:`atomic_dir` make them); return what was removed. Call it only while holding the
    folder's lock: another writer's temporaries in flight look the same. Subfolders of
    ``folder`` named in ``skip`` are left alone (e.g. ones with locks of their own).

    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (d / "a.json").write_text("{}")
    >>> _ = (d / ".a.json.k3j2.tmp.json").write_text("{")  # a killed write of a.json
    >>> (d / "ckpt" / ".step-1.x9.tmp").mkdir(parents=True)  # a killed checkpoint
    >>> [p.name for p in remove_leftovers(d)]
    ['.a.json.k3j2.tmp.json', '.step-1.x9.tmp']
    >>> sorted(p.name for p in d.rglob("*"))
    ['a.json', 'ckpt']
    """
    removed, folder = [], Path(folder)
    for p in sorted(folder.rglob(f".*{TMP_MARK}*"), key=lambda q: len(q.parts)):
        parts = p.relative_to(folder).parts
        if len(parts) > 1 and parts[0] in skip:
            continue
        if not (p.exists() or p.is_symlink()):
            continue  # inside a folder removed already
        if p.is_dir() and not p.is_symlink():
            shutil.rmtree(p, ignore_errors=True)
        else:
            p.unlink(missing_ok=True)
        removed.append(p)
    return removed


def file_sha256(path: str | os.PathLike[str]) -> str:
    """The SHA-256 of a file's bytes, read in 1 MiB chunks."""
    h = hashlib.sha256()
    with Path(path).open("rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def write_text_atomic(path: str | Path, text: str) -> None:
    with atomic_path(path) as tmp:
        tmp.write_text(text)


def write_json_atomic(path: str | Path, obj: Any) -> None:
    """``obj`` as indented JSON (values JSON cannot hold are written with ``str``)."""
    write_text_atomic(path, json.dumps(obj, indent=2, default=str))


def read_json(path: str | Path) -> Any:
    """A JSON file, or :class:`~visreward.errors.StoreError` naming it when it is empty or
    damaged (e.g. a zero-length file left by a power loss on a file system without
    ordered writes)."""
    from visreward.errors import StoreError

    path = Path(path)
    try:
        return json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise StoreError(f"{str(path)!r} is damaged ({exc.__class__.__name__}: {exc})") from None


def ensure_dir(path: str | Path, what: str = "folder") -> Path:
    """Make folder ``path`` (and its parents), or :class:`~visreward.errors.ConfigError`
    naming it and why it cannot be made, before any long work starts."""
    from visreward.errors import ConfigError

    path = Path(path)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except (FileExistsError, NotADirectoryError):
        raise ConfigError(
            f"{what} {str(path)!r} cannot be made: it or a folder above it is a file"
        ) from None
    except OSError as exc:
        raise ConfigError(f"{what} {str(path)!r} cannot be made: {exc.strerror}") from None
    if not os.access(path, os.W_OK):
        raise ConfigError(f"{what} {str(path)!r} is not writable")
    return path
