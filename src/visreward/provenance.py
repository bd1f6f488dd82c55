"""What every result records about how it was made: package versions, git commit, plugins."""

from __future__ import annotations

import platform
import subprocess
from importlib import metadata
from pathlib import Path
from typing import Any

_PACKAGES = (
    "visreward", "numpy", "torch", "mujoco", "gymnasium", "gymnasium-robotics",
    "stable-baselines3", "h5py", "scikit-learn", "onnxruntime",
)


def package_version(name: str) -> str:
    """The installed version of distribution ``name``, or ``"not installed"``."""
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return "not installed"


def package_versions() -> dict[str, str]:
    return {"python": platform.python_version(), **{n: package_version(n) for n in _PACKAGES}}


def git_commit() -> str:
    """The commit of the visreward checkout (``"unknown"`` outside a git checkout)."""
    here = Path(__file__).resolve().parent
    try:
        out = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=here, capture_output=True, text=True, timeout=5
        )
        commit = out.stdout.strip() if out.returncode == 0 else "unknown"
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=here, capture_output=True, text=True, timeout=5,
        )
        if commit != "unknown" and dirty.stdout.strip():
            commit += "-dirty"
        return commit
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def origin() -> dict[str, str]:
    """Who wrote a file: user and host (recorded, so a reader can tell a foreign run)."""
    import getpass
    import socket

    try:
        user = getpass.getuser()
    except (KeyError, OSError):
        import os

        user = str(os.getuid())
    return {"user": user, "host": socket.gethostname()}


def provenance() -> dict[str, Any]:
    """Versions, commit, author, and the plugins loaded in this process (where a task of
    one's own came from: see :mod:`visreward.plugins`)."""
    from visreward.devices import devices
    from visreward.plugins import plugin_records

    return {"versions": package_versions(), "git_commit": git_commit(), "written_by": origin(),
            "plugins": plugin_records(), "devices": devices()}


def foreign_origin(recorded: dict[str, Any] | None) -> str | None:
    """A warning when ``recorded`` (a file's ``written_by``) names another user or machine
    than this one, or names none; ``None`` when it is this user on this machine."""
    here = origin()
    if not recorded:
        return "it records no author (written by an older visreward or by hand)"
    if recorded.get("user") != here["user"] or recorded.get("host") != here["host"]:
        return (f"it was written by user {recorded.get('user')!r} on "
                f"{recorded.get('host')!r}, not by {here['user']!r} on {here['host']!r}")
    return None
